// BSAC (and SAC, the one-node BSN) behind the Learner interface: its settings table, its
// registry entry, and the collection side (replay, warm-up, update schedule).
#include <cmath>
#include <stdexcept>

#include "algo/bsac.h"
#include "algo/registry.h"

namespace bsac::algo {
namespace {

BsnSpec SpecFor(const BsacConfig& c, const LearnerContext& ctx) {
  return ctx.structure_toml.empty() ? LoadBsn(c.bsn, ctx.action_size)
                                    : ParseBsnToml(ctx.structure_toml, ctx.action_size, c.bsn);
}

}  // namespace

const SettingsTable<BsacConfig>& BsacSettingsTable() {
  using C = BsacConfig;
  static const SettingsTable<C> table = [] {
    SettingsTable<C> t;
    AddOffPolicySettings(t, "BSN preset (see `bsac bsn list`; sac: plain SAC) or TOML spec file")
          .Add("critic_lr", &C::critic_lr, "critic (and value) learning rate", Positive<double>())
          .Add("alpha_lr", &C::alpha_lr, "temperature learning rate", Positive<double>())
          .Choice("entropy_weighting", &C::weighting,
                  {{"mean", EntropyWeighting::kMean},
                   {"sum", EntropyWeighting::kSum},
                   {"per-node", EntropyWeighting::kPerNode}},
                  "mean (the paper: alpha/m per node), sum, or per-node temperatures")
          .Choice("entropy_space", &C::entropy_space,
                  {{"env", EntropySpace::kEnv}, {"squashed", EntropySpace::kSquashed}},
                  "where the target entropy -|A| is met: env (the env's action units) or "
                  "squashed (tanh space, as softlearning and SB3); differ where actions are not "
                  "in [-1, 1] (Humanoid)")
          .Choice("variant", &C::variant,
                  {{"target-q", Variant::kTargetQ}, {"v-network", Variant::kValueNetwork}},
                  "target-q (SAC v2) or v-network (the paper's: V net, reward scale 2, fixed "
                  "temperature)")
          .Add("reward_scale", &C::reward_scale,
               "rewards are multiplied by this in the critic target (v-network's default: 2)",
               {[](const double& k) { return std::isfinite(k) && k > 0; }, "positive and finite"})
          .Add("auto_alpha", &C::auto_alpha, "tune the temperature (v-network's default: false)")
          .Add("initial_alpha", &C::initial_alpha, "initial (or fixed) temperature",
               Positive<double>(), {"--alpha"})
          .Add("max_grad_norm", &C::max_grad_norm, "gradient-norm clipping, 0: off", AtLeast(0.0))
          .Add("shard_size", &C::shard_size,
               "samples per update shard, fixed across thread counts (0: 128, or batch/4 above "
               "512)",
               AtLeast(0))
          .Implies("variant", std::string("v-network"),
                   {{"reward_scale", 2.0}, {"auto_alpha", false}});
    return t;
  }();
  return table;
}

Algorithm BsacAlgorithm() {
  Algorithm a;
  a.name = "bsac";
  a.summary = "Bayesian Soft Actor-Critic over a BSN actor (--bsn sac: SAC)";
  a.defaults = [] { return BsacSettingsTable().Make(); };
  a.label = [](const Settings& s) { return SettingsOf<BsacConfig>(s).bsn; };
  a.check = [](const Settings& s, const LearnerContext& ctx) {
    SpecFor(SettingsOf<BsacConfig>(s), ctx);
  };
  a.create = [](const Settings& s, const LearnerContext& ctx) -> std::unique_ptr<Learner> {
    BsacConfig c = SettingsOf<BsacConfig>(s);
    c.seed = ctx.seed;
    return std::make_unique<BsacLearner>(SpecFor(c, ctx), ctx.obs_size, ctx.action_scale, c,
                                         ctx.threads, ctx.num_envs);
  };
  return a;
}

std::string BsacLearner::Summary() const {
  const BsnSpec& s = actor_.spec();
  const std::string temperature =
      config_.auto_alpha ? "tuned" : "fixed at " + FormatSetting(config_.initial_alpha);
  return std::string(s.num_nodes() == 1 ? "SAC" : "BSAC") + " with BSN '" + s.name() + "' (" +
         std::to_string(s.num_nodes()) + " nodes), critic variant " + ToString(config_.variant) +
         " (reward scale " + FormatSetting(config_.reward_scale) + ", temperature " + temperature +
         ")";
}

std::vector<MetricColumn> BsacLearner::MetricColumns() const {
  std::vector<MetricColumn> cols = {
      {"critic_loss", true}, {"actor_loss", true}, {"alpha_loss", false}, {"mean_q", false}};
  if (config_.variant == Variant::kValueNetwork) cols.push_back({"value_loss", true});
  const BsnSpec& s = actor_.spec();
  if (log_alpha_.size() == 1) {
    cols.push_back({"alpha", false});
  } else {
    for (const auto& n : s.nodes()) cols.push_back({"alpha_" + n.name, false});
  }
  for (const auto& n : s.nodes()) cols.push_back({"entropy_" + n.name, false});
  return cols;
}

std::vector<double> BsacLearner::Metrics() const {
  const UpdateStats& st = last_stats_;
  std::vector<double> v = {st.critic_loss, st.actor_loss, st.alpha_loss, st.mean_q};
  if (config_.variant == Variant::kValueNetwork) v.push_back(st.value_loss);
  const size_t temperatures = log_alpha_.size(), nodes = actor_.spec().num_nodes();
  for (size_t i = 0; i < temperatures; ++i) v.push_back(i < st.alpha.size() ? st.alpha[i] : 0.0);
  for (size_t i = 0; i < nodes; ++i) v.push_back(i < st.entropy.size() ? st.entropy[i] : 0.0);
  return v;
}

void BsacLearner::SetMetrics(const std::vector<double>& v) {
  const bool v_net = config_.variant == Variant::kValueNetwork;
  const size_t temperatures = log_alpha_.size(), nodes = actor_.spec().num_nodes();
  const size_t fixed = v_net ? 5 : 4;
  if (v.size() != fixed + temperatures + nodes) {
    throw std::invalid_argument("BSAC metrics: " + std::to_string(v.size()) + " values for " +
                                std::to_string(fixed + temperatures + nodes) + " columns");
  }
  UpdateStats st;
  st.critic_loss = v[0];
  st.actor_loss = v[1];
  st.alpha_loss = v[2];
  st.mean_q = v[3];
  if (v_net) st.value_loss = v[4];
  st.alpha.assign(v.begin() + fixed, v.begin() + fixed + temperatures);
  st.entropy.assign(v.begin() + fixed + temperatures, v.end());
  last_stats_ = st;
}

namespace {

// A row over an arena with its Adam state and, when `target` is not null, its target arena.
NetworkRow ArenaRow(std::string name, kernels::ParamArena& arena, std::vector<NamedTensor> tensors,
                    kernels::Adam& adam, std::vector<FileAttribute> attributes,
                    kernels::ParamArena* target = nullptr, std::string target_name = "") {
  NetworkRow row;
  row.name = std::move(name);
  row.params = arena.data();
  row.size = arena.size();
  row.tensors = std::move(tensors);
  for (const auto& v : arena.views()) row.covered += v.size;
  row.optimizer = &adam;
  if (target != nullptr) {
    row.target = target->data();
    row.target_name = std::move(target_name);
    row.target_attributes = attributes;
  }
  row.attributes = std::move(attributes);
  return row;
}

}  // namespace

std::vector<NetworkRow> BsacLearner::Networks() {
  std::vector<NetworkRow> rows;
  rows.push_back(ArenaRow("actor", actor_params_, actor_.ReadableTensors(actor_params_),
                          actor_opt_, actor_.Describe()));
  const bool v_net = config_.variant == Variant::kValueNetwork;
  rows.push_back(ArenaRow("critic", critic_params_,
                          critic_.ReadableTensors(critic_params_, "critic/"), critic_opt_,
                          critic_.Describe(), v_net ? nullptr : &critic_target_params_,
                          "critic_target"));
  rows.back().attributes.push_back({"", "variant", ToString(config_.variant)});
  if (v_net) {
    rows.push_back(ArenaRow("value", value_params_, value_.ReadableTensors(value_params_, "value/"),
                            value_opt_, value_.Describe(), &value_target_params_,
                            "value_target"));
  }

  NetworkRow temperature;
  temperature.name = "temperature";
  const int64_t t = static_cast<int64_t>(log_alpha_.size());
  temperature.params = log_alpha_.data();
  temperature.size = t;
  temperature.tensors = {{"log_alpha", {t}, {{0, 0, t}}}};
  temperature.covered = t;
  temperature.optimizer = &alpha_opt_;
  temperature.optimizer_name = "alpha";
  temperature.flat_moments = true;
  temperature.attributes = {{"", "weighting", ToString(config_.weighting)}};
  rows.push_back(std::move(temperature));
  return rows;
}

std::vector<FileAttribute> BsacLearner::Attributes() const {
  return {{"optimizer", "algorithm",
           std::string("Adam (PyTorch's formula); m, v per tensor in the weights' layout")}};
}

std::vector<Learner::Identity> BsacLearner::Identities() const {
  // Files without the attribute predate the V-network variant: target-q.
  return {{{"critic", "variant", ToString(config_.variant)},
           "target-q",
           "set variant = \"{}\" to load it"}};
}

std::vector<FileAttribute> BsacLearner::StructureAttributes() const {
  return BsnAttributes(actor_.spec());
}

}  // namespace bsac::algo
