#!/usr/bin/env python3
"""The policy's joint entropy over a window of each run's evaluations, per group of seeds.

A BSN's per-node entropies (metrics.csv's entropy_<node> columns, each node's entropy given its
parents' actions) add up to the joint policy's entropy by the chain rule, so runs of BSAC and of
SAC can be compared on it: whether SAC at BSAC's effective temperature matches BSAC's entropy is
what makes the temperature control of docs/reproduction.md a control.

    /usr/bin/python3 experiments/joint_entropy.py experiments/records/walker2d-300k --from 150000 --to 300000
"""
import argparse
import csv
import os
import re
import statistics


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("records", help="folder of run folders (each with metrics.csv)")
    p.add_argument("--from", dest="lo", type=float, default=0, help="first env step of the window")
    p.add_argument("--to", dest="hi", type=float, default=float("inf"), help="last env step")
    args = p.parse_args()
    groups = {}
    for run in sorted(os.listdir(args.records)):
        path = os.path.join(args.records, run, "metrics.csv")
        if not os.path.isfile(path):
            continue
        with open(path, newline="") as f:
            rows = [r for r in csv.DictReader(f) if r["kind"] == "eval"]
        nodes = [k for k in (rows[0] if rows else {}) if k.startswith("entropy_")]
        window = [sum(float(r[k]) for k in nodes) for r in rows
                  if args.lo <= float(r["step"]) <= args.hi]
        if not nodes or not window:
            continue
        group = re.sub(r"_?seed=\d+", "", run)
        groups.setdefault(group, []).append((run, statistics.mean(window), min(window), max(window),
                                             float(rows[-1].get("alpha", "nan"))))
    print(f"| group | per seed: mean joint entropy (nats), steps {args.lo:.0f}-{args.hi:.0f} "
          "[min, max] | last alpha |")
    print("|---|---|---|")
    for group, runs in groups.items():
        seeds = "; ".join(f"{m:.2f} [{lo:.2f}, {hi:.2f}]" for _, m, lo, hi, _ in runs)
        alphas = ", ".join(f"{a:.3g}" for *_, a in runs)
        print(f"| {group} | {seeds} | {alphas} |")


if __name__ == "__main__":
    main()
