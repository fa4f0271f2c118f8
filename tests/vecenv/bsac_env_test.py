#!/usr/bin/python3
"""tools/bsac_env.py against `bsac rollout`: the actions of a rollout file, replayed through the
Python env of the same seed, give the file's observations, rewards and episode ends bit for bit.
Then the wrapper's refusals. Usage: bsac_env_test.py BSAC_BINARY LIBBSAC_ENV TMPDIR"""
import math
import os
import subprocess
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import bsac_env  # noqa: E402


def replay(binary, tmp, task, seed, steps):
    path = os.path.join(tmp, f"bsac_env_test_{task}.h5")
    subprocess.run([binary, "rollout", "--env", task, "--steps", str(steps), "--seed", str(seed),
                    "--out", path], check=True, capture_output=True)
    with h5py.File(path, "r") as f:
        action, obs, next_obs = f["action"][:], f["obs"][:], f["next_obs"][:]
        reward, terminated, truncated = f["reward"][:], f["terminated"][:], f["truncated"][:]
    os.remove(path)
    env = bsac_env.Env(task, seed=seed)
    o = env.reset()
    ends = 0
    for t in range(steps):
        assert np.array_equal(o, obs[t]), f"{task} step {t}: observation differs"
        o, r, term, trunc, _ = env.step(action[t])
        assert np.array_equal(o, next_obs[t]), f"{task} step {t}: next observation differs"
        assert r == reward[t], f"{task} step {t}: reward {r} against {reward[t]}"
        assert (term, trunc) == (bool(terminated[t]), bool(truncated[t])), f"{task} step {t}"
        if term or trunc:
            ends += 1
            o = env.reset()
    assert ends > 0, f"{task}: no episode ended in {steps} random steps"
    env.close()
    return ends


def expect_error(fn, text):
    try:
        fn()
    except ValueError as e:
        assert text in str(e), f"message {e!r} lacks {text!r}"
        return
    raise AssertionError(f"no error (expected one with {text!r})")


def main():
    binary, library, tmp = sys.argv[1:4]
    bsac_env.library(library)
    for task in ["Hopper-v2", "Walker2d-v2"]:
        print(f"{task}: {replay(binary, tmp, task, 5, 400)} episodes replayed bit for bit")
    expect_error(lambda: bsac_env.Env("hopper-v2"), "case-exact")
    env = bsac_env.Env("Hopper-v2", seed=1)
    expect_error(lambda: env.step(np.zeros(3)), "bsac_env_reset")
    env.reset()
    expect_error(lambda: env.step(np.zeros(4)), "expected (3,)")
    expect_error(lambda: env.step([0.0, math.nan, 0.0]), "action[1]")
    assert "Humanoid-v2" in bsac_env.task_names()
    # A snapshot taken mid-episode continues bit for bit in another env.
    a, b = bsac_env.Env("Walker2d-v2", seed=2), bsac_env.Env("Walker2d-v2", seed=3)
    a.reset()
    steps = [np.full(6, 0.3 * np.sin(t), dtype=np.float32) for t in range(60)]
    for act in steps[:20]:
        a.step(act)
    b.restore(a.snapshot())
    for act in steps[20:]:
        ra, rb = a.step(act), b.step(act)
        assert np.array_equal(ra[0], rb[0]) and ra[1:4] == rb[1:4]
        if ra[2] or ra[3]:
            break
    expect_error(lambda: bsac_env.Env("Hopper-v2").restore(a.snapshot()), "bsac_env_restore")
    print("refusals: ok")


if __name__ == "__main__":
    main()
