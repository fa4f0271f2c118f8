#!/usr/bin/env python3
"""Two TD3 / DDPG updates in PyTorch (float64), recorded as test data for tests/algo/td3_test.cc.

Written from the TD3 paper's algorithm (Fujimoto et al. 2018, and its authors' TD3.py /
OurDDPG.py): target policy smoothing a' = clip(mu'(s') + clip(sigma eps, -c, c), -1, 1), the
min of twin target critics, the critics' MSE, and every `delay` updates the actor's -Q1(s, mu(s))
and the Polyak step of both targets. The actor is the DAG actor of bsac_update.py used
deterministically (tanh of its mean head). Tensors are written under the C++ parameter names.
Needs Debian's python3-torch; run from the project root:
    /usr/bin/python3 tests/reference/td3_update.py > tests/algo/td3_update_reference.txt
"""
import os
import sys

import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(__file__))
from bsac_update import PRESETS, Actor, linear, write  # noqa: E402

torch.set_default_dtype(torch.float64)
H, B = 16, 8
GAMMA, TAU, LR = 0.99, 0.05, 1e-3
POLICY_NOISE, NOISE_CLIP = 0.2, 0.3


class Critic:
    """One or two Q heads over concat(obs, action), named as the C++ fused critic."""

    def __init__(self, gen, obs_size, action_size, heads):
        self.obs_size, self.heads = obs_size, heads
        self.q = [[linear(gen, obs_size + action_size, H), linear(gen, H, H), linear(gen, H, 1)]
                  for _ in range(heads)]

    def params(self):
        return [t for q in self.q for l in q for t in l]

    def __call__(self, obs, action):
        outs = []
        for (w0, b0), (w1, b1), (w2, b2) in self.q:
            h = F.relu(torch.cat([obs, action], 1) @ w0.T + b0)
            h = F.relu(h @ w1.T + b1)
            outs.append((h @ w2.T + b2).squeeze(1))
        return outs

    def named(self):
        o = self.obs_size
        pre = ["q1/", "q2/"] if self.heads == 2 else [""]
        out = {
            "critic/layer0/state_weight": torch.cat([q[0][0][:, :o] for q in self.q]),
            "critic/layer0/action_weight": torch.cat([q[0][0][:, o:] for q in self.q]),
            "critic/layer0/bias": torch.cat([q[0][1] for q in self.q]),
            "critic/layer1/bias": torch.cat([q[1][1] for q in self.q]),
            "critic/out/bias": torch.cat([q[2][1] for q in self.q]),
        }
        for p, q in zip(pre, self.q):
            out[f"critic/{p}layer1/weight"] = q[1][0]
            out[f"critic/{p}out/weight"] = q[2][0]
        return out


def copy_of(net, make):
    target = make()
    for t, s in zip(target.params(), net.params()):
        t.data.copy_(s.data)
    return target


def case(preset, algo, seed):
    twin, smoothing, delay = (True, True, 2) if algo == "td3" else (False, False, 1)
    obs_size, action_size, nodes = PRESETS[preset]
    gen = torch.Generator().manual_seed(seed)
    actor = Actor(gen, obs_size, nodes)
    critic = Critic(gen, obs_size, action_size, 2 if twin else 1)
    actor_t = copy_of(actor, lambda: Actor(torch.Generator().manual_seed(0), obs_size, nodes))
    critic_t = copy_of(critic, lambda: Critic(torch.Generator().manual_seed(0), obs_size,
                                              action_size, 2 if twin else 1))
    obs = torch.randn(B, obs_size, generator=gen)
    next_obs = torch.randn(B, obs_size, generator=gen)
    action = torch.rand(B, action_size, generator=gen) * 1.8 - 0.9
    reward = torch.randn(B, generator=gen)
    terminated = (torch.rand(B, generator=gen) < 0.25).double()
    # eps of each update, [A x B] in action index order (as the C++ test hands it over).
    eps = [torch.randn(action_size, B, generator=gen) * 2 for _ in range(2)]
    zeros = torch.zeros(B, action_size)

    print(f"case {preset} {algo} {obs_size} {action_size} {H} {B}")
    for k, v in actor.named().items():
        write("init/" + k, v)
    for k, v in critic.named().items():
        write("init/" + k, v)
    for k, v in [("obs", obs), ("next_obs", next_obs), ("action", action), ("reward", reward),
                 ("terminated", terminated), ("eps0", eps[0]), ("eps1", eps[1])]:
        write("batch/" + k, v)

    actor_opt = torch.optim.Adam(actor.params(), lr=LR)
    critic_opt = torch.optim.Adam(critic.params(), lr=LR)
    for u in range(2):
        with torch.no_grad():
            a2 = actor_t(next_obs, zeros)[0]
            if smoothing:
                a2 = (a2 + (POLICY_NOISE * eps[u].T).clamp(-NOISE_CLIP, NOISE_CLIP)).clamp(-1, 1)
            qs = critic_t(next_obs, a2)
            qt = torch.min(*qs) if twin else qs[0]
            y = reward + GAMMA * (1 - terminated) * qt
        critic_loss = sum(F.mse_loss(q, y) for q in critic(obs, action))
        critic_opt.zero_grad()
        critic_loss.backward()
        critic_opt.step()
        write(f"loss/critic{u}", critic_loss)
        if (u + 1) % delay == 0:
            actor_loss = -critic(obs, actor(obs, zeros)[0])[0].mean()
            actor_opt.zero_grad()
            actor_loss.backward()
            actor_opt.step()
            write(f"loss/actor{u}", actor_loss)
            with torch.no_grad():
                for t, s in zip(actor_t.params() + critic_t.params(), actor.params() + critic.params()):
                    t.mul_(1 - TAU).add_(TAU * s)
    for prefix, a, c in [("after/", actor, critic), ("target/", actor_t, critic_t)]:
        for k, v in a.named().items():
            write(prefix + k, v)
        for k, v in c.named().items():
            write(prefix + k, v)
    print("end")


if __name__ == "__main__":
    print("# format: td3-update-reference v1 (tests/reference/td3_update.py)")
    case("hopper-3p", "td3", 1)
    case("walker2d-5p", "td3", 2)
    case("hopper-3p", "ddpg", 3)
