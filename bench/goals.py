#!/usr/bin/env python3
"""Measures every goal of the performance issues on this machine and says which it meets.

One command for a machine class the figures lack (e.g. an AVX2 Zen 3 when the last figures came
from an AVX-512 Zen 5). The goals ("one core, fully used"; "one binary for every x86-64"):
  - one thread, batch 256: every Update row >= 0.75 of the one-thread FMA peak;
  - two threads, batch 256: >= 1.8x the one-thread rate, and the spread of the two-thread rate
    over the rounds no larger than the one-thread row's or than NOISE_FLOOR (3%: two
    one-second readings of a one-thread row on a quiet VM differ by up to that much, so
    comparing two spreads below it compares noise). Each two-thread row reports the
    machine's own two-thread scaling of a bare FMA loop just before and after it
    (machine_scaling); a reading taken while that was under 1.9 (a shared host taking a vCPU
    away) is measured again, up to --retries times, and the table says so. The same probe
    times a cache line's round trip between the two CPUs (core_to_core_ns): a host that places
    the vCPUs further apart raises it, and the update's two-thread gain falls with it;
  - batch 1024, one thread: >= 0.8 of the peak;
  - end to end (`bsac bench`, 1 env, 1 thread): >= 0.95 of the update-only rate;
  - batch-1 actor, hopper-3p and humanoid-5p, under each SIMD kernel set the CPU has (avx512,
    avx2; the portable copy uses OpenBLAS's gemv and has no goal): <= 1.3x the time to read its
    weights once (ActProbe's paired ratio).
Ratios are taken within one run of the benchmark (its own FMA peak, its own floor), so they
travel between machines; the machine should be quiet (pause background runs first) and the
OpenBLAS overrides are removed for the children, as the bench reference requires.

    /usr/bin/python3 bench/goals.py --build build --rounds 2 --out docs/bench-log/NAME

Writes OUT/goals.md (the table) and the raw JSON of every run beside it.
"""
import argparse
import datetime
import json
import os
import re
import statistics
import subprocess
import sys

ROWS = ("sac", "hopper-3p", "walker2d-5p", "humanoid-5p")


def child_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    env.update(extra)
    return env


def run_json(cmd, path, **extra):
    subprocess.run(cmd, check=True, env=child_env(**extra), stdout=subprocess.DEVNULL)
    with open(path) as f:
        return json.load(f)


UPDATE_PATTERN = re.compile(r"^Update/([a-z0-9-]+)/([A-Za-z0-9]+)/batch:(\d+)/threads:(\d+)/")
NOISE_FLOOR = 0.03  # spreads below this are measurement noise (see the module's docstring)
QUIET_SCALING = 1.9  # the bare FMA loop's two-thread gain below which the machine was disturbed


def update_run(bench, path, filt):
    """{(preset, task, batch, threads): benchmark row} of one run of update_bench."""
    data = run_json([bench, f"--benchmark_filter={filt}", "--benchmark_min_time=1",
                     "--benchmark_format=json", f"--benchmark_out={path}"], path)
    rows = {}
    for b in data["benchmarks"]:
        m = UPDATE_PATTERN.match(b["name"])
        if m:
            rows[(m.group(1), m.group(2), int(m.group(3)), int(m.group(4)))] = b
    return rows


def update_rows(bench, out, rounds, retries):
    """{key: [peak_frac per round]}, {key: [updates/s per round]}, {key: [(machine_scaling,
    core_to_core_ns) per round]} and {key: [notes]}: a two-thread reading taken on a disturbed
    machine is taken again."""
    frac, rate, machine, notes = {}, {}, {}, {}
    for r in range(rounds):
        rows = update_run(bench, os.path.join(out, f"update_bench_r{r + 1}.json"),
                          "^Update/(" + "|".join(ROWS) +
                          ")/[A-Za-z0-9]+/(batch:256/threads:(1|2)|batch:1024/threads:1)/")
        for key, b in rows.items():
            scaling = b.get("machine_scaling")
            for attempt in range(retries if key[3] == 2 else 0):
                if scaling is None or scaling >= QUIET_SCALING:
                    break
                notes.setdefault(key, []).append(f"round {r + 1}: machine {scaling:.2f}, measured again")
                again = update_run(bench, os.path.join(out, f"update_bench_r{r + 1}_retry{attempt + 1}_"
                                                       f"{key[0]}_{key[1]}.json"),
                                   f"^Update/{key[0]}/{key[1]}/batch:{key[2]}/threads:{key[3]}/")
                b = again.get(key, b)
                scaling = b.get("machine_scaling")
            frac.setdefault(key, []).append(b["peak_frac"])
            rate.setdefault(key, []).append(b["updates_per_s"])
            if scaling is not None:
                machine.setdefault(key, []).append((scaling, b.get("core_to_core_ns", float("nan"))))
    return frac, rate, machine, notes


def act_rows(bench, out, isa, rounds):
    ratios = {}
    for r in range(rounds):
        path = os.path.join(out, f"act_{isa}_r{r + 1}.json")
        data = run_json([bench, "--benchmark_filter=^Act/(hopper-3p|humanoid-5p)/[A-Za-z0-9-]+/batch:1/threads:1/",
                         "--benchmark_min_time=0.5", "--benchmark_format=json",
                         f"--benchmark_out={path}"], path, BSAC_ISA=isa)
        for b in data["benchmarks"]:
            _, preset, task = b["name"].split("/")[:3]
            ratios.setdefault((preset, task), []).append(b["paired_ratio"])
    return ratios


def spread(values):
    return (max(values) - min(values)) / statistics.median(values) if len(values) > 1 else 0.0


def verdict(ok):
    return "n/a" if ok is None else "yes" if ok else "**no**"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default="build", help="build folder (bench/update_bench, engine/bsac)")
    p.add_argument("--rounds", type=int, default=2, help="runs of each benchmark (spreads need 2)")
    p.add_argument("--retries", type=int, default=3,
                   help="new measurements of a two-thread row taken on a disturbed machine")
    p.add_argument("--out", required=True, help="folder for goals.md and the raw JSON")
    args = p.parse_args()
    bench = os.path.join(args.build, "bench", "update_bench")
    bsac = os.path.join(args.build, "engine", "bsac")
    for tool in (bench, bsac):
        if not os.access(tool, os.X_OK):
            sys.exit(f"goals: {tool} is missing; build with -DBSAC_BUILD_BENCH=ON (the default) first")
    os.makedirs(args.out, exist_ok=True)

    version = subprocess.run([bsac, "--version"], check=True, capture_output=True, text=True,
                             env=child_env()).stdout
    isas = re.search(r"this CPU: ([a-z0-9, ]+);", version).group(1).split(", ")
    cpu = "unknown CPU"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    l2 = subprocess.run(["getconf", "LEVEL2_CACHE_SIZE"], capture_output=True, text=True).stdout.strip()
    commit = subprocess.run(["git", "-C", os.path.dirname(os.path.abspath(__file__)), "describe",
                             "--always", "--dirty", "--abbrev=7"], capture_output=True, text=True).stdout.strip()

    frac, rate, machine, notes = update_rows(bench, args.out, args.rounds, args.retries)
    # The portable copy has no batch-1 product of its own (OpenBLAS's gemv): no goal for it.
    acts = {isa: act_rows(bench, args.out, isa, args.rounds) for isa in isas if isa != "generic"}
    e2e = []
    for r in range(args.rounds):
        path = os.path.join(args.out, f"bsac_bench_r{r + 1}.json")
        data = run_json([bsac, "bench", "--threads", "1", "--json", path,
                         "--csv", os.path.join(args.out, f"bsac_bench_r{r + 1}.csv")], path)
        e2e += [x["of_update_only"] for x in data["results"] if x["section"] == "train"]

    md = [f"# Performance goals on {cpu}",
          "",
          f"{datetime.date.today()}, commit {commit or '?'}, kernels {version.splitlines()[-1].split(': ', 1)[-1]}, "
          f"L2 {int(l2) // 1024 if l2.isdigit() else '?'} KB per core, {args.rounds} rounds, OpenBLAS "
          f"overrides unset. Made by `bench/goals.py --rounds {args.rounds}`.",
          "",
          f"| row | 1 thread, batch 256 (>= 0.75) | 2 threads / 1 (>= 1.8) | spread 2 threads <= max(1 thread, {NOISE_FLOOR:.0%}) | "
          f"1 thread, batch 1024 (>= 0.8) | machine: 2-thread FMA scaling (quiet >= {QUIET_SCALING}) / core-to-core round trip |",
          "|---|---|---|---|---|---|"]
    failed = []
    tasks = sorted({(k[0], k[1]) for k in frac}, key=lambda t: (ROWS.index(t[0]), t[1]))
    if not tasks:
        failed.append("no Update rows were measured (did the benchmark names change?)")
    for preset, task in tasks:
        name = f"{preset} {task}"
        one, two = frac.get((preset, task, 256, 1), []), rate.get((preset, task, 256, 2), [])
        one_rate = rate.get((preset, task, 256, 1), [])
        big = frac.get((preset, task, 1024, 1), [])
        if not (one and two and one_rate and big):
            failed.append(f"{name}: rows missing")
            md.append(f"| {name} | no data | no data | no data | no data | |")
            continue
        scaling = [t / o for t, o in zip(two, one_rate)]
        stable = spread(two) <= max(spread(one_rate), NOISE_FLOOR) if args.rounds > 1 else None
        ok = [min(one) >= 0.75, min(scaling) >= 1.8, stable, min(big) >= 0.8]
        quiet = machine.get((preset, task, 256, 2), [])
        failed += [f"{name}: {g}" for g, good in zip(("batch 256", "2 threads", "stability", "batch 1024"), ok)
                   if good is False]
        md.append(f"| {name} | {', '.join(f'{v:.2f}' for v in one)} {verdict(ok[0])} | "
                  f"{', '.join(f'{v:.2f}' for v in scaling)} {verdict(ok[1])} | " +
                  (f"{spread(two):.1%} vs {spread(one_rate):.1%} {verdict(ok[2])}" if stable is not None
                   else "n/a (one round)") +
                  f" | {', '.join(f'{v:.2f}' for v in big)} {verdict(ok[3])} | "
                  f"{', '.join(f'{v:.2f} / {ns:.0f} ns' for v, ns in quiet) or 'not reported'} |")
    retried = [f"{k[0]} {k[1]} {n}" for k, ns in sorted(notes.items()) for n in ns]
    if retried:
        md += ["", "Two-thread rows measured again because the machine itself did not scale: " +
               "; ".join(retried) + "."]
    e2e_ok = bool(e2e) and min(e2e) >= 0.95
    if not e2e_ok:
        failed.append("end to end" if e2e else "end to end: no train row in bsac bench's JSON")
    md += ["", f"End to end (`bsac bench --threads 1`, hopper-3p, 1 env) over the update alone "
               f"(>= 0.95): {', '.join(f'{v:.2f}' for v in e2e) or 'no data'} {verdict(e2e_ok)}",
           "", "| batch-1 actor, paired ratio over reading its weights once (<= 1.3) | " +
           " | ".join(acts) + " |", "|---|" + "---|" * len(acts)]
    rows = sorted({key for ratios in acts.values() for key in ratios})
    if not rows:
        failed.append("no batch-1 actor rows were measured")
    for key in rows:
        cells = []
        for isa, ratios in acts.items():
            values = ratios.get(key, [])
            good = bool(values) and max(values) <= 1.3
            if not good:
                failed.append(f"act {key[0]} {key[1]} {isa}")
            cells.append(f"{', '.join(f'{v:.2f}' for v in values) or 'no data'} {verdict(good)}")
        md.append(f"| {key[0]} {key[1]} | " + " | ".join(cells) + " |")
    md += ["", "Missed: " + ("; ".join(failed) if failed else "none")]
    with open(os.path.join(args.out, "goals.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
