#include "engine/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>

namespace bsac::engine {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long long s = static_cast<long long>(seconds);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, s / 60 % 60);
  return fmt::format("{:02}:{:02}", s / 60, s % 60);
}

std::string Return(double r) { return std::isfinite(r) ? fmt::format("{:.1f}", r) : "-"; }

}  // namespace

Progress::Progress(std::FILE* out, int verbosity, double log_every_seconds)
    : out_(out), verbosity_(verbosity), log_every_(log_every_seconds), live_(isatty(fileno(out)) != 0) {}

std::string Progress::Format(const ProgressState& s) {
  const double pct = s.total > 0 ? 100.0 * s.step / s.total : 0;
  const double eta = s.env_steps_per_second > 0 ? (s.total - s.step) / s.env_steps_per_second : NAN;
  return fmt::format("step {}/{} ({:.1f}%)  {:.0f} env steps/s  {:.0f} updates/s  train {}  eval {}  "
                     "elapsed {}  ETA {}",
                     s.step, s.total, pct, s.env_steps_per_second, s.updates_per_second,
                     Return(s.last_train_return), Return(s.last_eval_return),
                     Duration(s.elapsed_seconds), Duration(eta));
}

void Progress::Update(const ProgressState& s, bool force) {
  if (verbosity_ < 1) return;
  const double now = Now();
  if (!force && now - last_draw_ < (live_ ? 0.25 : log_every_)) return;
  last_draw_ = now;
  if (live_) {
    fmt::print(out_, "\r\033[K{}", Format(s));
    line_open_ = true;
  } else {
    fmt::print(out_, "{}\n", Format(s));
  }
  std::fflush(out_);
}

void Progress::Message(const std::string& text, int min_verbosity) {
  if (verbosity_ < min_verbosity) return;
  if (line_open_) {
    fmt::print(out_, "\r\033[K");
    line_open_ = false;
    last_draw_ = -1e9;  // redraw at the next Update
  }
  fmt::print(out_, "{}\n", text);
  std::fflush(out_);
}

void Progress::Finish() {
  if (line_open_) fmt::print(out_, "\n");
  line_open_ = false;
  std::fflush(out_);
}

}  // namespace bsac::engine
