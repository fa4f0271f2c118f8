#!/usr/bin/env python3
"""Soak test of a long training run: samples its process every interval and judges the trends.

Starts `bsac train ...` (everything after `--`), or watches a running one (--pid with --run),
and every --interval seconds records resident memory, open file descriptors, threads and the
run's progress (the newest row of its metrics.csv). After --duration seconds the run gets
SIGINT (a clean stop with a checkpoint). Then it reports, over the samples after the replay
buffer is full (--full-after env steps):
  - resident memory: the range, the least-squares slope in MB per hour, and the peak of the
    first and the last third (a leak raises the last third's peak; a transient allocation
    that is given back does not);
  - env steps per CPU-second of the process between samples (the run's own speed, whatever
    else the machine is doing) and per wall second: slope in % of the mean per hour;
  - file descriptors and threads: first and last counts.
Usage:
  tools/soak.py --out soak.csv --duration 7200 --full-after 50000 -- \\
      bsac train --env Hopper-v2 --replay 50000 --steps 10000000 --threads 1 --out /tmp/soak
  tools/soak.py --out soak.csv --pid 1234 --run /path/to/run --duration 3600
  tools/soak.py --out soak.csv --judge --full-after 50000 --run NAME   (judge saved samples again)
Exit status 0; the verdict is printed and written to <out>.md. No third-party modules.
"""
import argparse
import csv
import os
import signal
import subprocess
import sys
import time


def proc_status(pid):
    fields = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            key, _, value = line.partition(":")
            fields[key] = value.strip()
    rss_kb = int(fields["VmRSS"].split()[0])
    threads = int(fields["Threads"])
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    return rss_kb / 1024.0, fds, threads


def cpu_seconds(pid):
    """User + system CPU time of the process (all its threads), in seconds."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def progress(run):
    """(step, wall_seconds) of the newest metrics row, or None."""
    path = os.path.join(run, "metrics.csv")
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 8192))
            lines = f.read().decode(errors="replace").strip().splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        parts = line.split(",")
        if len(parts) > 2 and parts[0] in ("train", "eval"):
            try:
                return int(parts[1]), float(parts[2])
            except ValueError:
                continue
    return None


def slope(xs, ys):
    """Least-squares slope of ys over xs, and its standard error (nan when undefined)."""
    n = len(xs)
    if n < 2:
        return float("nan"), float("nan")
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx <= 0:
        return float("nan"), float("nan")
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    if n < 3:
        return b, float("nan")
    residual = sum((y - my - b * (x - mx)) ** 2 for x, y in zip(xs, ys)) / (n - 2)
    return b, (residual / sxx) ** 0.5


def verdict(rows, run, interval, full_after, code):
    """The report's text for samples rows (the CSV's columns, as numbers)."""
    full = [r for r in rows if r[4] >= full_after]
    lines = [f"# Soak of {run}", "",
             f"{len(rows)} samples every {interval:.0f} s over {rows[-1][0] / 3600:.2f} h"
             if rows else "no samples", ""]
    if len(full) >= 3:
        hours = [r[0] / 3600 for r in full]
        rss = [r[1] for r in full]
        # Speed between samples: per CPU-second of the process (steps between the samples'
        # CPU readings) and per wall second of the run (its metrics rows' clock).
        cpu_rates, wall_rates, rate_t = [], [], []
        has_cpu = all(len(r) > 6 for r in full)  # older samples files have no cpu_s column
        for prev, cur in zip(full, full[1:]):
            dcpu = cur[6] - prev[6] if has_cpu else 1.0
            dwall, dstep = cur[5] - prev[5], cur[4] - prev[4]
            if dcpu > 0 and dwall > 0 and dstep > 0:
                cpu_rates.append(dstep / dcpu)
                wall_rates.append(dstep / dwall)
                rate_t.append(cur[0] / 3600)
        if not has_cpu:
            cpu_rates = []

        def trend(rates):
            if not rates:
                return "not recorded" if not has_cpu else "no progress between samples"
            mean = sum(rates) / len(rates)
            b, se = slope(rate_t, rates)
            return (f"mean {mean:.1f}, slope {b / mean * 100:+.2f} +- {se / mean * 100:.2f} % "
                    f"of the mean per hour (+- one standard error)")

        third = max(1, len(full) // 3)
        first_peak = max(r[1] for r in full[:third])
        last_peak = max(r[1] for r in full[-third:])
        lines += [
            f"after the buffer is full (step >= {full_after}): {len(full)} samples, "
            f"{hours[0]:.2f} h to {hours[-1]:.2f} h",
            "",
            "| measure | value |",
            "|---|---|",
            f"| resident memory | {min(rss):.1f} to {max(rss):.1f} MB, slope "
            f"{slope(hours, rss)[0]:+.2f} MB/h |",
            f"| resident memory, peak of the first and the last third | {first_peak:.1f} MB, "
            f"{last_peak:.1f} MB |",
            f"| env steps per CPU-second | {trend(cpu_rates)} |",
            f"| env steps per wall second | {trend(wall_rates)} |",
            f"| file descriptors | {full[0][2]} at first, {full[-1][2]} at last, max "
            f"{max(r[2] for r in full)} |",
            f"| threads | {full[0][3]} at first, {full[-1][3]} at last |",
        ]
    else:
        lines.append(f"fewer than 3 samples after step {full_after}: no trend")
    if code is not None:
        lines += ["", f"the run exited with {code} after SIGINT (0: a clean stop)"]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="CSV of the samples (a .md verdict beside it)")
    ap.add_argument("--interval", type=float, default=60.0, help="seconds between samples")
    ap.add_argument("--duration", type=float, help="seconds to watch")
    ap.add_argument("--full-after", type=int, default=0,
                    help="env steps after which the replay buffer is full (trends start there)")
    ap.add_argument("--pid", type=int, help="watch this running process instead of starting one")
    ap.add_argument("--run", help="its run folder (with --pid; else the command's --out)")
    ap.add_argument("--judge", action="store_true",
                    help="judge the samples already in --out again (with --run naming the run)")
    ap.add_argument("--exit-code", type=int,
                    help="with --judge: the run's exit status after SIGINT, for the report")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- bsac train ...")
    a = ap.parse_args()
    command = a.command[1:] if a.command[:1] == ["--"] else a.command
    if a.judge:
        try:
            with open(a.out, newline="") as f:
                rows = [[int(v) if v.lstrip("-").isdigit() else float(v) for v in r]
                        for r in list(csv.reader(f))[1:]]
        except (OSError, ValueError) as e:
            ap.error(f"cannot read the samples in {a.out}: {e}")
        return write_verdict(a.out, verdict(rows, a.run or a.out, a.interval, a.full_after,
                                            a.exit_code))
    if a.duration is None:
        ap.error("--duration is needed to watch a run")

    child = None
    if a.pid:
        pid, run = a.pid, a.run
        if not run:
            ap.error("--pid needs --run")
    else:
        if not command:
            ap.error("give a command after --, or --pid")
        run = command[command.index("--out") + 1] if "--out" in command else None
        if not run:
            ap.error("the command needs --out RUN so that its progress can be read")
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        pid = child.pid

    start = time.time()
    rows = []
    with open(a.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["elapsed_s", "rss_mb", "fds", "threads", "step", "run_wall_s", "cpu_s"])
        while time.time() - start < a.duration:
            if child is not None and child.poll() is not None:
                break
            try:
                rss, fds, threads = proc_status(pid)
                cpu = cpu_seconds(pid)
            except (OSError, KeyError):
                break  # the process is gone
            p = progress(run) or (0, 0.0)
            row = [round(time.time() - start, 1), round(rss, 2), fds, threads, p[0], p[1],
                   round(cpu, 2)]
            rows.append(row)
            w.writerow(row)
            f.flush()
            time.sleep(a.interval)
    code = None
    if child is not None:
        if child.poll() is None:
            child.send_signal(signal.SIGINT)
        code = child.wait()

    return write_verdict(a.out, verdict(rows, run, a.interval, a.full_after, code))


def write_verdict(out, text):
    sys.stdout.write(text)
    with open(os.path.splitext(out)[0] + ".md", "w") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
