#!/usr/bin/env python3
"""One difference tested over several tasks at once: a stratified permutation test.

Each --pair is one task's comparison, group a against group b (run folders NAME_seed=K in a
records folder, as `bsac report` groups them). A seed's score is the mean of its last 5
evaluations at or before --budget, as in `bsac report`. The statistic is the sum over tasks of
(mean of a - mean of b), each task weighted alike; its null distribution relabels seeds within
each task only (seeds of one task are never swapped with another's), exactly over every
combination of relabellings when there are at most --exact-limit, else over --draws seeded
random ones. With one pair it is `bsac report`'s permutation p.

    /usr/bin/python3 experiments/pooled_permutation.py --budget 300000 \\
        --pair experiments/records/walker2d-300k:modern_bsn=walker2d-5p \\
               experiments/records/structure-300k:modern_bsn=walker2d-5p-noparents \\
        --pair experiments/records/hopper-300k:modern_bsn=hopper-3p \\
               experiments/records/structure-hopper-300k:modern_bsn=independent-3
"""
import argparse
import csv
import itertools
import math
import os
import random
import re
import sys


def scores(spec, budget):
    """The scores of the seeds of group `spec` (FOLDER:GROUP), in seed order."""
    folder, sep, group = spec.rpartition(":")
    if not sep or not folder or not group:
        sys.exit(f"pooled_permutation: {spec}: expected FOLDER:GROUP")
    found = {}
    for run in os.listdir(folder):
        m = re.fullmatch(re.escape(group) + r"_seed=(\d+)", run)
        path = os.path.join(folder, run, "metrics.csv")
        if not m or not os.path.isfile(path):
            continue
        with open(path, newline="") as f:
            ev = [float(r["return"]) for r in csv.DictReader(f)
                  if r["kind"] == "eval" and float(r["step"]) <= budget]
        if not ev:
            sys.exit(f"pooled_permutation: {run} has no evaluation at or before {budget:.0f} steps")
        last = ev[-5:]
        found[int(m.group(1))] = sum(last) / len(last)
    if not found:
        sys.exit(f"pooled_permutation: no runs {group}_seed=K in {folder}")
    return [found[k] for k in sorted(found)]


def differences(a, b):
    """mean(x) - mean(y) for every split of a + b into groups of len(a) and len(b)."""
    pool, n = a + b, len(a)
    total = sum(pool)
    out = []
    for idx in itertools.combinations(range(len(pool)), n):
        x = sum(pool[i] for i in idx)
        out.append(x / n - (total - x) / len(b))
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--pair", nargs=2, action="append", required=True, metavar=("A", "B"),
                   help="one task's groups, each FOLDER:GROUP")
    p.add_argument("--budget", type=float, required=True, help="env steps of the scores")
    p.add_argument("--exact-limit", type=int, default=2_000_000)
    p.add_argument("--draws", type=int, default=200_000)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    observed, dists = 0.0, []
    print("| a | b | seeds | mean a | mean b | a - b |\n|---|---|---|---|---|---|")
    for a_spec, b_spec in args.pair:
        a, b = scores(a_spec, args.budget), scores(b_spec, args.budget)
        d = sum(a) / len(a) - sum(b) / len(b)
        observed += d
        dists.append(differences(a, b))
        print(f"| {a_spec} | {b_spec} | {len(a)} against {len(b)} | {sum(a) / len(a):.0f} | "
              f"{sum(b) / len(b):.0f} | {d:+.0f} |")
    combos = math.prod(len(d) for d in dists)
    tol = 1e-9 * max(1.0, abs(observed))
    if combos <= args.exact_limit:
        extreme = sum(abs(sum(c)) >= abs(observed) - tol for c in itertools.product(*dists))
        how = f"exact over {combos} relabellings"
    else:
        rng = random.Random(args.seed)
        extreme = sum(abs(sum(rng.choice(d) for d in dists)) >= abs(observed) - tol
                      for _ in range(args.draws))
        combos, how = args.draws, f"{args.draws} random relabellings, seed {args.seed}"
    print(f"\nsum over tasks of a - b: {observed:+.0f}; two-sided p {extreme / combos:.3f} ({how})")


if __name__ == "__main__":
    main()
