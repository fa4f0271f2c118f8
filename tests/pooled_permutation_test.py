#!/usr/bin/env python3
"""experiments/pooled_permutation.py against hand-computed p-values.

Task 1: a = [0, 1], b = [2]; its three splits give a - b = -1.5, 0, +1.5. Task 2: a = [3],
b = [0, 0]; its splits give +3, -1.5, -1.5. One task: observed -1.5, two of three splits as far
out, p = 2/3. Both: observed +1.5; of the 9 sums (-1.5|0|+1.5 plus 3|-1.5|-1.5) seven are at
least 1.5 in size, p = 7/9. Each seed's score is the mean of its last 5 evaluations within the
budget, so a later evaluation beyond the budget must not count.
Usage: pooled_permutation_test.py SOURCE_DIR
"""
import subprocess
import sys
import tempfile
from pathlib import Path


def run(folder: Path, group: str, seed: int, scores):
    d = folder / f"{group}_seed={seed}"
    d.mkdir(parents=True)
    rows = ["kind,step,wall_seconds,episode,return,length,eval_std,eval_min,eval_max"]
    rows += [f"eval,{5000 * (i + 1)},1,{i},{v},1000,0,0,0" for i, v in enumerate(scores)]
    rows.append("eval,999999,1,9,1e6,1000,0,0,0")  # beyond the budget
    (d / "metrics.csv").write_text("\n".join(rows) + "\n")


def main() -> int:
    script = Path(sys.argv[1]) / "experiments" / "pooled_permutation.py"
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        # Scores as means of several evaluations: 0 = mean(-1, 1), the last five of six.
        run(root / "t1", "a", 0, [50, -1, 1, -1, 1, 0])
        run(root / "t1", "a", 1, [1])
        run(root / "t1", "b", 0, [2])
        run(root / "t2", "a", 0, [3])
        run(root / "t2", "b", 0, [0])
        run(root / "t2", "b", 1, [0])
        cases = [
            ([("t1:a", "t1:b")], "-2", "0.667"),
            ([("t1:a", "t1:b"), ("t2:a", "t2:b")], "+2", "0.778"),
        ]
        for pairs, total, p in cases:
            cmd = [sys.executable, str(script), "--budget", "500000"]
            for a, b in pairs:
                cmd += ["--pair", str(root / a), str(root / b)]
            out = subprocess.run(cmd, capture_output=True, text=True)
            want = f"two-sided p {p} (exact"
            if out.returncode != 0 or want not in out.stdout or f"a - b: {total};" not in out.stdout:
                print(f"FAIL {pairs}: want p {p}, sum {total}\n{out.stdout}{out.stderr}")
                failures += 1
        # Drawn relabellings approach the exact p.
        cmd = [sys.executable, str(script), "--budget", "500000", "--exact-limit", "1",
               "--draws", "20000", "--pair", str(root / "t1:a"), str(root / "t1:b"),
               "--pair", str(root / "t2:a"), str(root / "t2:b")]
        out = subprocess.run(cmd, capture_output=True, text=True)
        p = float(out.stdout.split("two-sided p ")[1].split()[0]) if "two-sided p " in out.stdout else -1
        if abs(p - 7 / 9) > 0.02:
            print(f"FAIL drawn p {p} against 7/9\n{out.stdout}{out.stderr}")
            failures += 1
        # A group with no runs is an error that names it.
        out = subprocess.run([sys.executable, str(script), "--budget", "1", "--pair",
                              str(root / "t1:zz"), str(root / "t1:b")], capture_output=True, text=True)
        if out.returncode == 0 or "no runs zz_seed=K" not in out.stderr:
            print(f"FAIL missing group\n{out.stdout}{out.stderr}")
            failures += 1
    print("ok" if failures == 0 else f"{failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
