#!/usr/bin/python3
"""TD3 in PyTorch on the engine's own env: an independent implementation to cross-check
`bsac train --algo td3` with. Where the two disagree at the same settings, the engine's learner
or its collection is at fault; where they agree, the env and the protocol are.

Written from the TD3 paper (Fujimoto et al. 2018, Algorithm 1) with the authors' later
defaults, which `--algo td3` follows: actor and twin critics 2 x 256 ReLU, Adam 3e-4, batch
256, gamma 0.99, tau 0.005, exploration N(0, 0.1), smoothing noise 0.2 clipped to 0.5, actor
and targets every 2 critic updates, uniform actions for the first 25k steps, one update per
step from then on, time limits bootstrapped. Every 5000 steps the deterministic policy is
evaluated on 10 episodes of a fresh env seeded seed + 100 (the authors' protocol).

Usage: td3_torch.py --task Walker2d-v2 --seed 0 --steps 300000 --out DIR [--random-steps N]
       [--lr X] [--batch N] [--hidden N] [--update-schedule step|episode] [--ddpg]
DIR/metrics.csv: step,eval_return,eval_length,train_episodes,seconds; DIR/config.json: the
settings and versions. DIR/state.pt holds the
whole state at the last evaluation (networks, optimisers, replay, random generators and the
env's snapshot); the same command continues from it, bit for bit with one thread.
Needs torch and numpy (/usr/bin/python3) and a build's libbsac_env.so (tools/bsac_env.py).
"""
import argparse
import copy
import io
import json
import os
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import bsac_env  # noqa: E402


def mlp(inputs, hidden, outputs):
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                         nn.ReLU(), nn.Linear(hidden, outputs))


class Critic(nn.Module):
    def __init__(self, obs, act, hidden, twin):
        super().__init__()
        self.q1 = mlp(obs + act, hidden, 1)
        self.q2 = mlp(obs + act, hidden, 1) if twin else None

    def forward(self, s, a):
        x = torch.cat([s, a], 1)
        q1 = self.q1(x)
        return q1, (self.q2(x) if self.q2 is not None else q1)


class Td3:
    def __init__(self, obs, act, args):
        self.actor = mlp(obs, args.hidden, act)
        self.critic = Critic(obs, act, args.hidden, not args.ddpg)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=args.lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=args.lr)
        self.updates = 0
        self.args = args

    def act(self, s):
        with torch.no_grad():
            return torch.tanh(self.actor(torch.as_tensor(s).unsqueeze(0)))[0].numpy()

    def update(self, s, a, r, s2, not_done):
        args = self.args
        self.updates += 1
        with torch.no_grad():
            noise = (torch.randn_like(a) * args.policy_noise).clamp(-args.noise_clip,
                                                                    args.noise_clip)
            a2 = (torch.tanh(self.actor_target(s2)) + noise).clamp(-1.0, 1.0)
            q1t, q2t = self.critic_target(s2, a2)
            y = r + not_done * args.gamma * torch.min(q1t, q2t)
        q1, q2 = self.critic(s, a)
        critic_loss = F.mse_loss(q1, y) + (F.mse_loss(q2, y) if not args.ddpg else 0.0)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()
        if self.updates % args.policy_delay == 0:
            actor_loss = -self.critic(s, torch.tanh(self.actor(s)))[0].mean()
            self.actor_opt.zero_grad()
            actor_loss.backward()
            self.actor_opt.step()
            with torch.no_grad():
                for net, target in ((self.actor, self.actor_target),
                                    (self.critic, self.critic_target)):
                    for p, pt in zip(net.parameters(), target.parameters()):
                        pt.mul_(1 - args.tau).add_(args.tau * p)

    def state(self):
        return {k: getattr(self, k).state_dict() for k in
                ("actor", "critic", "actor_target", "critic_target", "actor_opt",
                 "critic_opt")} | {"updates": self.updates}

    def load(self, state):
        for k, v in state.items():
            if k == "updates":
                self.updates = v
            else:
                getattr(self, k).load_state_dict(v)


def to_env(a, low, high):
    return (low + (a + 1.0) * 0.5 * (high - low)).astype(np.float32)


def evaluate(agent, task, seed, episodes=10):
    env = bsac_env.Env(task, seed=seed + 100)
    returns, lengths = [], []
    for _ in range(episodes):
        s, done, ret, n = env.reset(), False, 0.0, 0
        while not done:
            s, r, term, trunc, _ = env.step(to_env(agent.act(s), env.low, env.high))
            ret, n, done = ret + r, n + 1, term or trunc
        returns.append(ret)
        lengths.append(n)
    env.close()
    return float(np.mean(returns)), float(np.mean(lengths))


def save(path, blob):
    buf = io.BytesIO()
    torch.save(blob, buf)
    with open(path + ".tmp", "wb") as f:
        f.write(buf.getvalue())
        f.flush()
        os.fsync(f.fileno())
    os.replace(path + ".tmp", path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--task", default="Walker2d-v2")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=300000)
    p.add_argument("--out", required=True)
    p.add_argument("--random-steps", type=int, default=25000)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--exploration-noise", type=float, default=0.1)
    p.add_argument("--policy-noise", type=float, default=0.2)
    p.add_argument("--noise-clip", type=float, default=0.5)
    p.add_argument("--policy-delay", type=int, default=2)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--tau", type=float, default=0.005)
    p.add_argument("--eval-every", type=int, default=5000)
    p.add_argument("--update-schedule", choices=["step", "episode"], default="step",
                   help="episode: the updates due run at each episode's end (the TD3 paper's "
                   "code of its time), as bsac's update_schedule")
    p.add_argument("--ddpg", action="store_true",
                   help="DDPG as the TD3 paper's OurDDPG (bsac --algo ddpg): one critic, no "
                   "target smoothing, no delay")
    args = p.parse_args()
    if args.ddpg:
        args.policy_noise, args.policy_delay = 0.0, 1
    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    os.makedirs(args.out, exist_ok=True)
    state_path = os.path.join(args.out, "state.pt")
    metrics_path = os.path.join(args.out, "metrics.csv")

    env = bsac_env.Env(args.task, seed=args.seed)
    o, a = env.obs_size, env.action_size
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    agent = Td3(o, a, args)
    cap = args.steps
    S = np.zeros((cap, o), np.float32)
    A = np.zeros((cap, a), np.float32)
    R = np.zeros((cap, 1), np.float32)
    S2 = np.zeros((cap, o), np.float32)
    ND = np.zeros((cap, 1), np.float32)
    t, episodes, seconds = 0, 0, 0.0
    s = env.reset()
    if os.path.exists(state_path):
        blob = torch.load(state_path, weights_only=False)
        # Options added since a state was written take their defaults, the behaviour before.
        saved = {**{k: p.get_default(k) for k in vars(args)}, **blob["args"]}
        if args.ddpg and not blob["args"].get("ddpg", False):
            saved["policy_noise"], saved["policy_delay"] = 0.0, 1
        if saved != vars(args):
            diff = {k: (saved[k], v) for k, v in vars(args).items() if saved[k] != v}
            sys.exit(f"{state_path} was written with other settings (saved, given): {diff}")
        if blob["t"] >= args.steps:
            print(f"td3_torch: {args.out} is complete ({blob['t']} steps)")
            return
        agent.load(blob["agent"])
        t, episodes, seconds, s = blob["t"], blob["episodes"], blob["seconds"], blob["obs"]
        for name, arr in zip(("S", "A", "R", "S2", "ND"), (S, A, R, S2, ND)):
            arr[:t] = blob[name]
        torch.set_rng_state(blob["torch_rng"])
        rng.bit_generator.state = blob["numpy_rng"]
        env.restore(blob["env"])
        with open(metrics_path) as f:
            rows = [line for line in f if line.startswith("step") or
                    int(line.split(",")[0]) <= t]
        with open(metrics_path, "w") as f:
            f.writelines(rows)
        print(f"td3_torch: resumed at step {t}", flush=True)
    else:
        with open(metrics_path, "w") as f:
            f.write("step,eval_return,eval_length,train_episodes,seconds\n")
        with open(os.path.join(args.out, "config.json"), "w") as f:
            json.dump({"args": vars(args), "torch": torch.__version__,
                       "env": bsac_env.library().bsac_env_version().decode()}, f, indent=1)

    start = time.time() - seconds
    while t < args.steps:
        if t < args.random_steps:
            u = rng.uniform(-1.0, 1.0, a).astype(np.float32)
        else:
            u = np.clip(agent.act(s) + rng.normal(0.0, args.exploration_noise, a), -1.0,
                        1.0).astype(np.float32)
        s2, r, term, trunc, _ = env.step(to_env(u, env.low, env.high))
        S[t], A[t], R[t, 0], S2[t], ND[t, 0] = s, u, r, s2, 0.0 if term else 1.0
        t += 1
        s = s2
        if term or trunc:
            episodes += 1
            s = env.reset()
        starts = max(args.random_steps, args.batch)
        if t >= starts and (args.update_schedule == "step" or term or trunc):
            while agent.updates < t - starts + 1:
                idx = rng.integers(0, t, args.batch)
                agent.update(*(torch.from_numpy(x[idx]) for x in (S, A, R, S2, ND)))
        if t % args.eval_every == 0:
            ret, length = evaluate(agent, args.task, args.seed)
            seconds = time.time() - start
            with open(metrics_path, "a") as f:
                f.write(f"{t},{ret:.3f},{length:.1f},{episodes},{seconds:.1f}\n")
            print(f"td3_torch {args.task} seed {args.seed}: step {t} eval {ret:.1f} "
                  f"(length {length:.0f}), {t / seconds:.0f} steps/s", flush=True)
            save(state_path, {"args": vars(args), "agent": agent.state(), "t": t,
                              "episodes": episodes, "seconds": seconds, "obs": s,
                              "S": S[:t], "A": A[:t], "R": R[:t], "S2": S2[:t], "ND": ND[:t],
                              "torch_rng": torch.get_rng_state(),
                              "numpy_rng": rng.bit_generator.state, "env": env.snapshot()})


if __name__ == "__main__":
    main()
