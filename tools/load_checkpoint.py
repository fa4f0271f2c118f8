#!/usr/bin/python3
"""Loads a bsac checkpoint with h5py and numpy only and prints the policy's deterministic action.

Rebuilds the DAG actor from the file alone (schema: docs/checkpoint-format.md): nodes run in the
order of /actor's `evaluation_order`; each sees concat(obs, the joint action at its layer0's
`input_action_indices`), applies relu(layer0), relu(layer1), head, and writes tanh(mean) to the
action indices it owns. The action is scaled to the task's bounds: low + (a + 1) / 2 (high - low).

Usage: load_checkpoint.py CHECKPOINT [--obs "x0,x1,..."]   (default observation: zeros)
Debian: apt-get install python3-h5py; run with /usr/bin/python3.
"""
import argparse
import sys

import h5py
import numpy as np


def deterministic_action(f, obs):
    """Tanh-space action a in [-1, 1]^A of the checkpoint's actor for one observation."""
    actor = f["actor"]
    action = np.zeros(int(actor.attrs["action_size"]))
    for name in actor.attrs["evaluation_order"]:
        node = actor[name]
        parents = np.asarray(node["layer0"].attrs["input_action_indices"], dtype=np.int64)
        x = np.concatenate([obs, action[parents]])
        h = np.maximum(node["layer0/weight"][()].astype(np.float64) @ x + node["layer0/bias"][()], 0)
        h = np.maximum(node["layer1/weight"][()].astype(np.float64) @ h + node["layer1/bias"][()], 0)
        out = node["head/weight"][()].astype(np.float64) @ h + node["head/bias"][()]
        owned = np.asarray(node.attrs["actions"], dtype=np.int64)
        action[owned] = np.tanh(out[: len(owned)])  # rows [0, A_n) are the mean
    return action


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--obs", help="comma-separated observation (default: zeros)")
    args = parser.parse_args()
    with h5py.File(args.checkpoint, "r") as f:
        if f.attrs.get("format") != "bsac-checkpoint" or f.attrs.get("version") != 1:
            sys.exit(f"{args.checkpoint}: not a bsac-checkpoint of version 1")
        obs_size = int(f["task"].attrs["obs_size"])
        obs = np.zeros(obs_size) if args.obs is None else np.array(
            [float(v) for v in args.obs.split(",")])
        if obs.shape != (obs_size,):
            sys.exit(f"--obs has {obs.size} values; task {f['task'].attrs['id']} needs {obs_size}")
        a = deterministic_action(f, obs)
        low, high = f["task/action_low"][()], f["task/action_high"][()]
        print(" ".join(f"{v:.9g}" for v in low + (a + 1) / 2 * (high - low)))


if __name__ == "__main__":
    main()
