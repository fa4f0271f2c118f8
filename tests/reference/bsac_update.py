#!/usr/bin/env python3
"""One BSAC update in PyTorch (float64), recorded as test data for tests/algo/bsac_test.cc.

For fixed tiny networks, a fixed minibatch and fixed noise it computes the critic, actor and
temperature losses (and the value loss of the paper's V-network variant), all gradients, and the
parameters after the update, exactly as algo/bsac.h describes the update. Tensors are written under the C++ parameter names.
Needs Debian's python3-torch; run from the project root:
    /usr/bin/python3 tests/reference/bsac_update.py > tests/algo/bsac_update_reference.txt
"""
import math

import torch
import torch.nn.functional as F

torch.set_default_dtype(torch.float64)
H, B = 16, 8
GAMMA, TAU, LR, ALPHA_LR, ALPHA0 = 0.99, 0.05, 1e-3, 1e-2, 0.5
# The V-network cases: the paper's fixed temperature 1 and reward scale 2.
V_ALPHA, V_REWARD_SCALE = 1.0, 2.0

PRESETS = {
    "hopper-3p": (11, 3, [("hip", [0], []), ("knee", [1], ["hip"]), ("ankle", [2], ["knee"])]),
    "walker2d-5p": (17, 6, [("hips", [0, 3], []), ("right_knee", [1], ["hips"]),
                            ("left_knee", [4], ["hips"]), ("right_ankle", [2], ["right_knee"]),
                            ("left_ankle", [5], ["left_knee"])]),
}


def eval_order(nodes):
    depth = {}
    def d(name):
        if name not in depth:
            parents = next(n for n in nodes if n[0] == name)[2]
            depth[name] = 0 if not parents else 1 + max(d(p) for p in parents)
        return depth[name]
    for n in nodes:
        d(n[0])
    return sorted(nodes, key=lambda n: (depth[n[0]], nodes.index(n)))


def linear(gen, fan_in, fan_out):
    w = (torch.rand(fan_out, fan_in, generator=gen) * 2 - 1) / math.sqrt(fan_in)
    b = (torch.rand(fan_out, generator=gen) * 2 - 1) / math.sqrt(fan_in)
    return w.requires_grad_(), b.requires_grad_()


def log_prob_tanh(mean, log_std, noise):
    log_std = torch.clamp(log_std, -20, 2)
    std = log_std.exp()
    u = mean + std * noise
    a = torch.tanh(u)
    logp = torch.distributions.Normal(mean, std).log_prob(u) - 2 * (math.log(2) - u - F.softplus(-2 * u))
    return a, logp.sum(-1)


class Actor:
    def __init__(self, gen, obs_size, nodes):
        self.obs_size, self.nodes = obs_size, eval_order(nodes)
        self.layers = {}
        for name, acts, parents in self.nodes:
            p = sum(len(next(n for n in nodes if n[0] == q)[1]) for q in parents)
            self.layers[name] = [linear(gen, obs_size + p, H), linear(gen, H, H), linear(gen, H, 2 * len(acts))]

    def params(self):
        return [t for ls in self.layers.values() for l in ls for t in l]

    def __call__(self, obs, noise):
        action = [None] * noise.shape[1]
        logps = {}
        for name, acts, parents in self.nodes:
            inputs = [obs] + [action[i].unsqueeze(1) for q in parents
                              for i in next(n for n in self.nodes if n[0] == q)[1]]
            (w0, b0), (w1, b1), (w2, b2) = self.layers[name]
            h = F.relu(torch.cat(inputs, 1) @ w0.T + b0)
            h = F.relu(h @ w1.T + b1)
            out = h @ w2.T + b2
            a, logp = log_prob_tanh(out[:, :len(acts)], out[:, len(acts):], noise[:, acts])
            for j, i in enumerate(acts):
                action[i] = a[:, j]
            logps[name] = logp
        return torch.stack(action, 1), logps

    def named(self):
        """Tensors under the C++ names (views of the parameters)."""
        out = {}
        w_state, b_state = [], []
        for name, _, parents in self.nodes:
            (w0, b0), (w1, b1), (w2, b2) = self.layers[name]
            w_state.append(w0[:, :self.obs_size])
            b_state.append(b0)
            if parents:
                out[f"actor/{name}/layer0_parents/weight"] = w0[:, self.obs_size:]
            out[f"actor/{name}/layer1/weight"], out[f"actor/{name}/layer1/bias"] = w1, b1
            out[f"actor/{name}/head/weight"], out[f"actor/{name}/head/bias"] = w2, b2
        out["actor/state_projection/weight"] = torch.cat(w_state, 0)
        out["actor/state_projection/bias"] = torch.cat(b_state, 0)
        return out


class Critic:
    def __init__(self, gen, obs_size, action_size):
        self.obs_size = obs_size
        self.q = [[linear(gen, obs_size + action_size, H), linear(gen, H, H), linear(gen, H, 1)] for _ in range(2)]

    def params(self):
        return [t for q in self.q for l in q for t in l]

    def __call__(self, obs, action):
        outs = []
        for (w0, b0), (w1, b1), (w2, b2) in self.q:
            h = F.relu(torch.cat([obs, action], 1) @ w0.T + b0)
            h = F.relu(h @ w1.T + b1)
            outs.append((h @ w2.T + b2).squeeze(1))
        return outs

    def named(self, grad=False):
        def g(t):
            return t.grad if grad else t
        q1, q2 = self.q
        o = self.obs_size
        return {
            "critic/layer0/state_weight": torch.cat([g(q1[0][0])[:, :o], g(q2[0][0])[:, :o]]),
            "critic/layer0/action_weight": torch.cat([g(q1[0][0])[:, o:], g(q2[0][0])[:, o:]]),
            "critic/layer0/bias": torch.cat([g(q1[0][1]), g(q2[0][1])]),
            "critic/q1/layer1/weight": g(q1[1][0]), "critic/q2/layer1/weight": g(q2[1][0]),
            "critic/layer1/bias": torch.cat([g(q1[1][1]), g(q2[1][1])]),
            "critic/q1/out/weight": g(q1[2][0]), "critic/q2/out/weight": g(q2[2][0]),
            "critic/out/bias": torch.cat([g(q1[2][1]), g(q2[2][1])]),
        }


class Value:
    def __init__(self, gen, obs_size):
        self.layers = [linear(gen, obs_size, H), linear(gen, H, H), linear(gen, H, 1)]

    def params(self):
        return [t for l in self.layers for t in l]

    def __call__(self, obs):
        (w0, b0), (w1, b1), (w2, b2) = self.layers
        h = F.relu(F.relu(obs @ w0.T + b0) @ w1.T + b1)
        return (h @ w2.T + b2).squeeze(1)

    def named(self, grad=False):
        def g(t):
            return t.grad if grad else t
        (w0, b0), (w1, b1), (w2, b2) = self.layers
        return {"value/layer0/state_weight": g(w0), "value/layer0/bias": g(b0),
                "value/layer1/weight": g(w1), "value/layer1/bias": g(b1),
                "value/out/weight": g(w2), "value/out/bias": g(b2)}


def write(name, t):
    values = t.detach().reshape(-1).tolist()
    print(f"tensor {name} {len(values)}")
    print(" ".join(f"{v:.10g}" for v in values))


def case(preset, weighting, seed, variant="target-q"):
    v_net = variant == "v-network"
    obs_size, action_size, nodes = PRESETS[preset]
    gen = torch.Generator().manual_seed(seed)
    actor, critic = Actor(gen, obs_size, nodes), Critic(gen, obs_size, action_size)
    target = Critic(gen, obs_size, action_size)
    for t, s in zip(target.params(), critic.params()):
        t.data.copy_(s.data)
    if v_net:
        value, value_target = Value(gen, obs_size), Value(gen, obs_size)
        for t, s in zip(value_target.params(), value.params()):
            t.data.copy_(s.data)
    order = actor.nodes
    m = len(order)
    n_alpha = m if weighting == "per-node" else 1
    log_alpha = torch.full((n_alpha,), math.log(V_ALPHA if v_net else ALPHA0), requires_grad=True)
    obs = torch.randn(B, obs_size, generator=gen)
    next_obs = torch.randn(B, obs_size, generator=gen)
    action = torch.rand(B, action_size, generator=gen) * 1.8 - 0.9
    reward = torch.randn(B, generator=gen)
    terminated = (torch.rand(B, generator=gen) < 0.25).double()
    next_noise = torch.randn(B, action_size, generator=gen)
    policy_noise = torch.randn(B, action_size, generator=gen)

    print(f"case {preset} {weighting} {variant} {obs_size} {action_size} {H} {B}")
    for k, v in actor.named().items():
        write("init/" + k, v)
    for k, v in critic.named().items():
        write("init/" + k, v)
    if v_net:
        for k, v in value.named().items():
            write("init/" + k, v)
    write("init/log_alpha", log_alpha)
    for k, v in [("obs", obs), ("next_obs", next_obs), ("action", action), ("reward", reward),
                 ("terminated", terminated), ("next_noise", next_noise), ("policy_noise", policy_noise)]:
        write("batch/" + k, v)

    alpha = log_alpha.detach().exp()
    c = [alpha[0] / m] * m if weighting == "mean" else [alpha[0]] * m if weighting == "sum" else list(alpha)
    critic_opt = torch.optim.Adam(critic.params(), lr=LR)
    actor_opt = torch.optim.Adam(actor.params(), lr=LR)
    alpha_opt = torch.optim.Adam([log_alpha], lr=ALPHA_LR)

    if v_net:
        # Value towards min Q(s, a) - sum c log pi, a ~ pi(s) drawn with the "next" noise; the
        # critic target from V'(s'); both from the networks before their steps.
        value_opt = torch.optim.Adam(value.params(), lr=LR)
        with torch.no_grad():
            av, logpv = actor(obs, next_noise)
            v_target = torch.min(*critic(obs, av)) - sum(c[k] * logpv[order[k][0]] for k in range(m))
            y = V_REWARD_SCALE * reward + GAMMA * (1 - terminated) * value_target(next_obs)
        value_loss = F.mse_loss(value(obs), v_target)
        value_opt.zero_grad()
        value_loss.backward()
        write("loss/value", value_loss)
        for k, v in value.named(grad=True).items():
            write("grad/" + k, v)
        value_opt.step()
    else:
        with torch.no_grad():
            a2, logp2 = actor(next_obs, next_noise)
            qt = torch.min(*target(next_obs, a2))
            soft_v = qt - sum(c[k] * logp2[order[k][0]] for k in range(m))
            y = reward + GAMMA * (1 - terminated) * soft_v
    q1, q2 = critic(obs, action)
    critic_loss = F.mse_loss(q1, y) + F.mse_loss(q2, y)
    critic_opt.zero_grad()
    critic_loss.backward()
    write("loss/critic", critic_loss)
    for k, v in critic.named(grad=True).items():
        write("grad/" + k, v)
    critic_opt.step()

    a, logp = actor(obs, policy_noise)
    q = torch.min(*critic(obs, a))
    actor_loss = (sum(c[k] * logp[order[k][0]] for k in range(m)) - q).mean()
    actor_opt.zero_grad()
    actor_loss.backward()
    write("loss/actor", actor_loss)
    grads = {}
    named = actor.named()
    # Gradients under the C++ names: slice the node first layers' gradients as the views do.
    for name, _, parents in order:
        (w0, b0), (w1, b1), (w2, b2) = actor.layers[name]
        if parents:
            grads[f"actor/{name}/layer0_parents/weight"] = w0.grad[:, obs_size:]
        grads[f"actor/{name}/layer1/weight"], grads[f"actor/{name}/layer1/bias"] = w1.grad, b1.grad
        grads[f"actor/{name}/head/weight"], grads[f"actor/{name}/head/bias"] = w2.grad, b2.grad
    grads["actor/state_projection/weight"] = torch.cat([actor.layers[n][0][0].grad[:, :obs_size] for n, _, _ in order])
    grads["actor/state_projection/bias"] = torch.cat([actor.layers[n][0][1].grad for n, _, _ in order])
    for k in named:
        write("grad/" + k, grads[k])
    actor_opt.step()

    logp_d = {k: v.detach() for k, v in logp.items()}
    if v_net:
        alpha_loss = torch.zeros(())  # the temperature is fixed
    elif weighting == "per-node":
        targets = [-len(order[k][1]) for k in range(m)]
        alpha_loss = sum(-(log_alpha[k] * (logp_d[order[k][0]] + targets[k])).mean() for k in range(m))
    else:
        joint = sum(logp_d.values())
        alpha_loss = -(log_alpha[0] * (joint + -action_size)).mean()
    if not v_net:
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
    write("loss/alpha", alpha_loss)

    with torch.no_grad():
        pairs = zip(value_target.params(), value.params()) if v_net else zip(target.params(), critic.params())
        for t, s in pairs:
            t.mul_(1 - TAU).add_(TAU * s)
    for k, v in actor.named().items():
        write("final/" + k, v)
    for k, v in critic.named().items():
        write("final/" + k, v)
    if v_net:
        for k, v in value.named().items():
            write("final/" + k, v)
        for k, v in value_target.named().items():
            write("final_target/" + k, v)
    else:
        for k, v in target.named().items():
            write("final_target/" + k, v)
    write("final/log_alpha", log_alpha)
    print("end")


if __name__ == "__main__":
    print(f"# format: bsac-update-reference v2; generated by tests/reference/bsac_update.py with "
          f"torch {torch.__version__} in float64")
    print(f"# hidden {H}, batch {B}, gamma {GAMMA}, tau {TAU}, lr {LR}, alpha_lr {ALPHA_LR}, alpha0 {ALPHA0}; "
          f"v-network cases: fixed alpha {V_ALPHA}, reward scale {V_REWARD_SCALE}")
    case("hopper-3p", "mean", 1)
    case("walker2d-5p", "mean", 2)
    case("walker2d-5p", "per-node", 3)
    case("hopper-3p", "sum", 4)
    case("hopper-3p", "mean", 5, "v-network")
    case("walker2d-5p", "mean", 6, "v-network")
