#!/usr/bin/python3
"""Loads a bsac checkpoint with h5py and numpy only and prints the policy's deterministic action.

Rebuilds the policy from the file alone (schema: docs/checkpoint-format.md), by the root
attribute `algorithm`:
- bsac, td3, ddpg: the DAG actor. Nodes run in the order of /actor's `evaluation_order`; each
  sees concat(obs, the joint action at its layer0's `input_action_indices`), applies
  relu(layer0), relu(layer1), head, and writes tanh(mean) to the action indices it owns. The
  action is scaled to the task's bounds: low + (a + 1) / 2 (high - low).
- ppo: the observation is normalised with /obs_normalizer (when enabled), the mean network
  tanh(layer0), tanh(layer1), out gives u, and the env action is clip(middle + u, low, high).

Usage: load_checkpoint.py CHECKPOINT [--obs "x0,x1,..."]   (default observation: zeros)
Debian: apt-get install python3-h5py; run with /usr/bin/python3.
"""
import argparse
import sys

import h5py
import numpy as np


def text(value):
    """A string attribute as str: files hold fixed-length UTF-8 (h5py gives bytes), older ones
    variable-length (str)."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8")
    return str(value)


def deterministic_action(f, obs):
    """Tanh-space action a in [-1, 1]^A of the checkpoint's actor for one observation."""
    actor = f["actor"]
    action = np.zeros(int(actor.attrs["action_size"]))
    for name in actor.attrs["evaluation_order"]:
        node = actor[text(name)]
        parents = np.asarray(node["layer0"].attrs["input_action_indices"], dtype=np.int64)
        x = np.concatenate([obs, action[parents]])
        h = np.maximum(node["layer0/weight"][()].astype(np.float64) @ x + node["layer0/bias"][()], 0)
        h = np.maximum(node["layer1/weight"][()].astype(np.float64) @ h + node["layer1/bias"][()], 0)
        out = node["head/weight"][()].astype(np.float64) @ h + node["head/bias"][()]
        owned = np.asarray(node.attrs["actions"], dtype=np.int64)
        action[owned] = np.tanh(out[: len(owned)])  # rows [0, A_n) are the mean
    return action


def ppo_env_action(f, obs, low, high):
    """Env action of the PPO checkpoint's policy mean for one raw observation."""
    norm = f["obs_normalizer"]
    x = obs.astype(np.float64)
    if norm.attrs["enabled"]:
        x = (x - norm["mean"][()]) / np.sqrt(norm["var"][()] + norm.attrs["epsilon"])
        x = np.clip(x, -norm.attrs["clip"], norm.attrs["clip"])
    actor = f["actor"]
    h = np.tanh(actor["layer0/weight"][()].astype(np.float64) @ x + actor["layer0/bias"][()])
    h = np.tanh(actor["layer1/weight"][()].astype(np.float64) @ h + actor["layer1/bias"][()])
    u = actor["out/weight"][()].astype(np.float64) @ h + actor["out/bias"][()]
    return np.clip((low + high) / 2 + u, low, high)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--obs", help="comma-separated observation (default: zeros)")
    args = parser.parse_args()
    with h5py.File(args.checkpoint, "r") as f:
        if text(f.attrs.get("format", "")) != "bsac-checkpoint" or f.attrs.get("version") != 1:
            sys.exit(f"{args.checkpoint}: not a bsac-checkpoint of version 1")
        obs_size = int(f["task"].attrs["obs_size"])
        obs = np.zeros(obs_size) if args.obs is None else np.array(
            [float(v) for v in args.obs.split(",")])
        if obs.shape != (obs_size,):
            sys.exit(f"--obs has {obs.size} values; task {text(f['task'].attrs['id'])} needs {obs_size}")
        low, high = f["task/action_low"][()], f["task/action_high"][()]
        if text(f.attrs.get("algorithm", "bsac")) == "ppo":
            env_action = ppo_env_action(f, obs, low, high)
        else:
            env_action = low + (deterministic_action(f, obs) + 1) / 2 * (high - low)
        print(" ".join(f"{v:.9g}" for v in env_action))


if __name__ == "__main__":
    main()
