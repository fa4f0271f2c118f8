#include "engine/config.h"

#include <toml++/toml.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace bsac::engine {
namespace {

// One table of every key: name -> how to read and write it.
template <typename Fn>
void ForEachField(RunConfig& c, Fn&& fn) {
  fn("env", c.env);
  fn("bsn", c.bsn);
  fn("steps", c.steps);
  fn("seed", c.seed);
  fn("out", c.out);
  fn("envs", c.envs);
  fn("threads", c.threads);
  fn("updates_per_step", c.updates_per_step);
  fn("random_steps", c.random_steps);
  fn("truncation_as_termination", c.truncation_as_termination);
  fn("hidden", c.hidden);
  fn("batch", c.batch);
  fn("replay_capacity", c.replay_capacity);
  fn("gamma", c.gamma);
  fn("tau", c.tau);
  fn("actor_lr", c.actor_lr);
  fn("critic_lr", c.critic_lr);
  fn("alpha_lr", c.alpha_lr);
  fn("entropy_weighting", c.entropy_weighting);
  fn("variant", c.variant);
  fn("reward_scale", c.reward_scale);
  fn("auto_alpha", c.auto_alpha);
  fn("initial_alpha", c.initial_alpha);
  fn("max_grad_norm", c.max_grad_norm);
  fn("shard_size", c.shard_size);
  fn("eval_every", c.eval_every);
  fn("eval_episodes", c.eval_episodes);
  fn("keep_checkpoints", c.keep_checkpoints);
  fn("save_replay", c.save_replay);
  fn("log_every_seconds", c.log_every_seconds);
  fn("verbosity", c.verbosity);
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("configuration: " + what);
}

}  // namespace

void RunConfig::Validate() const {
  Require(steps > 0, "steps must be positive");
  Require(envs >= 1 && envs <= 4096, "envs must be in 1..4096, got " + std::to_string(envs));
  Require(threads >= 0, "threads must be >= 0 (0: all cores)");
  Require(updates_per_step >= 0, "updates_per_step must be >= 0");
  Require(random_steps >= 0, "random_steps must be >= 0");
  Require(hidden > 0 && hidden % 16 == 0, "hidden must be a positive multiple of 16, got " +
                                              std::to_string(hidden));
  Require(batch > 0, "batch must be positive");
  Require(replay_capacity >= batch, "replay_capacity must be at least batch");
  Require(gamma >= 0 && gamma <= 1, "gamma must be in [0, 1]");
  Require(tau > 0 && tau <= 1, "tau must be in (0, 1]");
  Require(actor_lr > 0 && critic_lr > 0 && alpha_lr > 0, "learning rates must be positive");
  Require(initial_alpha > 0, "initial_alpha must be positive");
  Require(shard_size >= 0, "shard_size must be positive, or 0 for the default");
  Require(eval_every > 0, "eval_every must be positive");
  Require(eval_episodes >= 0 && eval_episodes <= 1000, "eval_episodes must be in 0..1000");
  Require(keep_checkpoints >= 1, "keep_checkpoints must be at least 1");
  Require(log_every_seconds > 0, "log_every_seconds must be positive");
  Require(!out.empty(), "out (the run folder) must be given");
  Require(std::isfinite(reward_scale) && reward_scale > 0, "reward_scale must be positive and finite");
  algo::ParseEntropyWeighting(entropy_weighting);  // throws for an unknown name
  algo::ParseVariant(variant);
}

algo::BsacConfig RunConfig::LearnerConfig() const {
  algo::BsacConfig c;
  c.hidden = hidden;
  c.gamma = gamma;
  c.tau = tau;
  c.actor_lr = actor_lr;
  c.critic_lr = critic_lr;
  c.alpha_lr = alpha_lr;
  c.max_grad_norm = max_grad_norm;
  c.weighting = algo::ParseEntropyWeighting(entropy_weighting);
  c.variant = algo::ParseVariant(variant);
  c.reward_scale = reward_scale;
  c.auto_alpha = auto_alpha;
  c.initial_alpha = initial_alpha;
  c.shard_size = shard_size;
  c.seed = seed;
  return c;
}

RunConfig DefaultsFor(const std::string& variant) {
  RunConfig c;
  c.variant = variant;
  if (variant == "v-network") {
    c.reward_scale = 2.0;
    c.auto_alpha = false;
  }
  return c;
}

int RunConfig::ResolvedThreads() const {
  if (threads > 0) return threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

void ApplyToml(const std::string& text, const std::string& source, RunConfig& config) {
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "config " << source << ": TOML error at line " << e.source().begin.line << ": "
      << e.description();
    throw std::invalid_argument(s.str());
  }
  std::string known;
  ForEachField(config, [&](const char* name, auto&) { known += (known.empty() ? "" : ", ") + std::string(name); });
  for (const auto& [key, node] : table) {
    bool found = false;
    ForEachField(config, [&](const char* name, auto& field) {
      if (key.str() != name) return;
      found = true;
      using T = std::decay_t<decltype(field)>;
      const std::string where = "config " + source + ": '" + std::string(name) + "' ";
      if constexpr (std::is_same_v<T, bool>) {
        const auto v = node.value_exact<bool>();
        if (!v) throw std::invalid_argument(where + "must be true or false");
        field = *v;
      } else if constexpr (std::is_integral_v<T>) {
        const auto v = node.value_exact<int64_t>();
        if (!v) throw std::invalid_argument(where + "must be an integer");
        if constexpr (std::is_unsigned_v<T>) {
          if (*v < 0) throw std::invalid_argument(where + "must not be negative");
        }
        field = static_cast<T>(*v);
      } else if constexpr (std::is_floating_point_v<T>) {
        const auto v = node.value<double>();  // integers are accepted for floats
        if (!v) throw std::invalid_argument(where + "must be a number");
        field = *v;
      } else {
        const auto v = node.value_exact<std::string>();
        if (!v) throw std::invalid_argument(where + "must be a string");
        field = *v;
      }
    });
    if (!found) {
      throw std::invalid_argument("config " + source + ": unknown key '" + std::string(key.str()) +
                                  "'; known keys: " + known);
    }
  }
}

std::string ToToml(const RunConfig& config) {
  RunConfig copy = config;
  toml::table table;
  ForEachField(copy, [&](const char* name, auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, uint64_t>) {
      table.insert(name, static_cast<int64_t>(field));
    } else {
      table.insert(name, field);
    }
  });
  std::ostringstream s;
  s << "# bsac run configuration (resolved: file and flags applied)\n" << table << "\n";
  return s.str();
}

}  // namespace bsac::engine
