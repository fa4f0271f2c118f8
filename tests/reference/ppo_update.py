#!/usr/bin/env python3
"""One PPO iteration in PyTorch (float64), recorded as test data for tests/algo/ppo_test.cc.

Written from CleanRL's ppo_continuous_action.py: GAE in its form (dones shifted by one step:
done[t] marks obs[t] as an episode's first), then epochs over the given minibatch orders with
per-minibatch advantage normalisation, the clipped surrogate, the clipped value loss, the
entropy bonus, clip_grad_norm_ over all parameters and one Adam (eps 1e-5) over both networks.
Old log-probabilities are perturbed so that the ratio clip is exercised from the first
minibatch. Tensors are written under the C++ parameter names.
Needs Debian's python3-torch; run from the project root:
    /usr/bin/python3 tests/reference/ppo_update.py > tests/algo/ppo_update_reference.txt
"""
import math

import torch

torch.set_default_dtype(torch.float64)
O, A, H, E, T = 5, 2, 8, 2, 4
N = E * T
EPOCHS, MINIBATCHES = 2, 2
GAMMA, LAMBDA, CLIP, VF, ENT, MAX_NORM, LR = 0.99, 0.95, 0.2, 0.5, 0.01, 0.5, 1e-3


def write(name, t):
    values = t.detach().reshape(-1).tolist()
    print(f"tensor {name} {len(values)}")
    print(" ".join(f"{v:.10g}" for v in values))


def mlp(gen, out):
    layers = []
    for fan_in, fan_out in [(O, H), (H, H), (H, out)]:
        w = (torch.randn(fan_out, fan_in, generator=gen) / math.sqrt(fan_in)).requires_grad_()
        b = (torch.randn(fan_out, generator=gen) * 0.1).requires_grad_()
        layers.append((w, b))
    return layers


def forward(layers, x):
    (w0, b0), (w1, b1), (w2, b2) = layers
    h = torch.tanh(x @ w0.T + b0)
    h = torch.tanh(h @ w1.T + b1)
    return h @ w2.T + b2


def named(prefix, layers):
    out = {}
    for name, (w, b) in zip(["layer0", "layer1", "out"], layers):
        out[f"{prefix}/{name}/weight"] = w
        out[f"{prefix}/{name}/bias"] = b
    return out


def main():
    print("# format: ppo-update-reference v1 (tests/reference/ppo_update.py)")
    gen = torch.Generator().manual_seed(7)
    actor, critic = mlp(gen, A), mlp(gen, 1)
    log_std = (torch.randn(A, generator=gen) * 0.3).requires_grad_()
    obs = torch.randn(N, O, generator=gen)                 # row t * E + e, normalised
    next_obs = torch.randn(E, O, generator=gen)
    action = torch.randn(N, A, generator=gen)
    reward = torch.randn(N, generator=gen)
    ended = torch.tensor([0, 0, 1, 0, 0, 1, 0, 0], dtype=torch.float64)  # row order t * E + e
    value = torch.randn(N, generator=gen) * 0.5
    with torch.no_grad():
        dist = torch.distributions.Normal(forward(actor, obs), log_std.exp())
        log_prob = dist.log_prob(action).sum(1) + torch.randn(N, generator=gen) * 0.4
        next_value = forward(critic, next_obs).squeeze(1)
    orders = [torch.randperm(N, generator=gen) for _ in range(EPOCHS)]

    print(f"case {O} {A} {H} {E} {T} {EPOCHS} {MINIBATCHES}")
    for k, v in {**named("actor", actor), **named("critic", critic)}.items():
        write("init/" + k, v)
    write("init/actor/log_std", log_std)
    for k, v in [("obs", obs), ("next_obs", next_obs), ("action", action), ("reward", reward),
                 ("ended", ended), ("value", value), ("log_prob", log_prob)]:
        write("rollout/" + k, v)
    write("order", torch.cat(orders).double())

    # GAE as CleanRL writes it, over [T, E] arrays: dones[t] = ended[t - 1].
    r, v, done_after = reward.view(T, E), value.view(T, E), ended.view(T, E)
    dones = torch.cat([torch.zeros(1, E), done_after[:-1]])
    next_done = done_after[-1]
    advantages = torch.zeros(T, E)
    last = torch.zeros(E)
    for t in reversed(range(T)):
        if t == T - 1:
            nonterminal, next_values = 1.0 - next_done, next_value
        else:
            nonterminal, next_values = 1.0 - dones[t + 1], v[t + 1]
        delta = r[t] + GAMMA * next_values * nonterminal - v[t]
        advantages[t] = last = delta + GAMMA * LAMBDA * nonterminal * last
    returns = advantages + v
    advantages, returns = advantages.reshape(-1), returns.reshape(-1)
    write("advantage", advantages)
    write("returns", returns)

    params = [p for l in actor + critic for p in l] + [log_std]
    opt = torch.optim.Adam(params, lr=LR, eps=1e-5)
    size = N // MINIBATCHES
    for epoch in range(EPOCHS):
        for start in range(0, N, size):
            mb = orders[epoch][start:start + size]
            mean = forward(actor, obs[mb])
            dist = torch.distributions.Normal(mean, log_std.exp())
            new_log_prob = dist.log_prob(action[mb]).sum(1)
            entropy = dist.entropy().sum(1)
            new_value = forward(critic, obs[mb]).view(-1)
            ratio = (new_log_prob - log_prob[mb]).exp()
            adv = advantages[mb]
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            pg_loss = torch.max(-adv * ratio, -adv * torch.clamp(ratio, 1 - CLIP, 1 + CLIP)).mean()
            unclipped = (new_value - returns[mb]) ** 2
            clipped = value[mb] + torch.clamp(new_value - value[mb], -CLIP, CLIP)
            v_loss = 0.5 * torch.max(unclipped, (clipped - returns[mb]) ** 2).mean()
            loss = pg_loss - ENT * entropy.mean() + VF * v_loss
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, MAX_NORM)
            opt.step()
            write(f"loss/policy{epoch}{start // size}", pg_loss)
            write(f"loss/value{epoch}{start // size}", v_loss)
    for k, v in {**named("actor", actor), **named("critic", critic)}.items():
        write("after/" + k, v)
    write("after/actor/log_std", log_std)
    print("end")


if __name__ == "__main__":
    main()
