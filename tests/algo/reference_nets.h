// Test support for algo: the DAG actor and twin critics as plain per-sample loops in double,
// reading the parameters by name from the arenas. They share no code with algo/ beyond the
// parameter names, so they can be wrong only in other ways.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "algo/actor.h"
#include "kernels/param_arena.h"

namespace bsac::testing {

// Parameters as doubles, by tensor index of the arena.
struct DoubleParams {
  const kernels::ParamArena* arena;
  std::vector<std::vector<double>> tensors;
  explicit DoubleParams(const kernels::ParamArena& a) : arena(&a) {
    for (int i = 0; i < static_cast<int>(a.views().size()); ++i) {
      const float* p = a.Param(i);
      tensors.emplace_back(p, p + a.views()[i].size);
    }
  }
  const std::vector<double>& operator[](const std::string& name) const {
    return tensors[arena->Find(name)];
  }
};

inline double Relu(double x) { return x > 0 ? x : 0; }

// Per-sample DAG actor: action_out[A] (tanh space, env order), log_prob_out[m] (spec node order).
// noise: [A] in env index order (the noise of action index j).
inline void ReferenceActor(const algo::DagActor& actor, const DoubleParams& p,
                           const std::vector<double>& obs, const std::vector<double>& noise,
                           std::vector<double>& action_out, std::vector<double>& log_prob_out) {
  const algo::BsnSpec& spec = actor.spec();
  const int h = actor.hidden(), o = actor.obs_size();
  const auto& lo = actor.config().log_std;
  action_out.assign(spec.action_size(), 0.0);
  log_prob_out.assign(spec.num_nodes(), 0.0);
  const auto& ws = p["actor/state_projection/weight"];
  const auto& bs = p["actor/state_projection/bias"];
  for (int k = 0; k < spec.num_nodes(); ++k) {
    const int i = spec.order()[k];
    const auto& node = spec.node(i);
    const std::string pre = "actor/" + node.name + "/";
    std::vector<double> parent_actions;
    for (int par : spec.parent_ids(i)) {
      for (int a : spec.node(par).actions) parent_actions.push_back(action_out[a]);
    }
    std::vector<double> h0(h), h1(h);
    for (int r = 0; r < h; ++r) {
      double z = bs[k * h + r];
      for (int j = 0; j < o; ++j) z += ws[(k * h + r) * o + j] * obs[j];
      if (!parent_actions.empty()) {
        const auto& wp = p[pre + "layer0_parents/weight"];
        for (size_t j = 0; j < parent_actions.size(); ++j) {
          z += wp[r * parent_actions.size() + j] * parent_actions[j];
        }
      }
      h0[r] = Relu(z);
    }
    const auto& w1 = p[pre + "layer1/weight"];
    const auto& b1 = p[pre + "layer1/bias"];
    for (int r = 0; r < h; ++r) {
      double z = b1[r];
      for (int j = 0; j < h; ++j) z += w1[r * h + j] * h0[j];
      h1[r] = Relu(z);
    }
    const auto& wh = p[pre + "head/weight"];
    const auto& bh = p[pre + "head/bias"];
    const int an = static_cast<int>(node.actions.size());
    for (int d = 0; d < an; ++d) {
      double mean = bh[d], log_std = bh[an + d];
      for (int j = 0; j < h; ++j) {
        mean += wh[d * h + j] * h1[j];
        log_std += wh[(an + d) * h + j] * h1[j];
      }
      log_std = std::min(std::max(log_std, double{lo.min}), double{lo.max});
      const double e = noise[node.actions[d]];
      const double u = mean + std::exp(log_std) * e;
      const double a = std::tanh(u);
      action_out[node.actions[d]] = a;
      // Gaussian log-density of u, minus log(1 - tanh(u)^2), computed the direct way.
      log_prob_out[i] += -0.5 * e * e - log_std - 0.5 * std::log(2 * M_PI) - std::log(1 - a * a);
    }
  }
}

}  // namespace bsac::testing

namespace bsac::testing {

// Per-sample twin critics: q_out[2] for obs[O] and action[A] (tanh space).
inline void ReferenceCritic(const DoubleParams& p, int hidden, const std::vector<double>& obs,
                            const std::vector<double>& action, double q_out[2]) {
  const int h = hidden, o = static_cast<int>(obs.size()), a = static_cast<int>(action.size());
  const auto& ws = p["critic/layer0/state_weight"];
  const auto& wa = p["critic/layer0/action_weight"];
  const auto& b0 = p["critic/layer0/bias"];
  const auto& b1 = p["critic/layer1/bias"];
  const auto& bo = p["critic/out/bias"];
  for (int g = 0; g < 2; ++g) {
    const std::string q = g == 0 ? "critic/q1/" : "critic/q2/";
    std::vector<double> h0(h), h1(h);
    for (int r = 0; r < h; ++r) {
      double z = b0[g * h + r];
      for (int j = 0; j < o; ++j) z += ws[(g * h + r) * o + j] * obs[j];
      for (int j = 0; j < a; ++j) z += wa[(g * h + r) * a + j] * action[j];
      h0[r] = Relu(z);
    }
    const auto& w1 = p[q + "layer1/weight"];
    for (int r = 0; r < h; ++r) {
      double z = b1[g * h + r];
      for (int j = 0; j < h; ++j) z += w1[r * h + j] * h0[j];
      h1[r] = Relu(z);
    }
    const auto& wo = p[q + "out/weight"];
    double out = bo[g];
    for (int j = 0; j < h; ++j) out += wo[j] * h1[j];
    q_out[g] = out;
  }
}

}  // namespace bsac::testing
