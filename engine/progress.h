// Progress of a training run: one live line on a terminal, or a plain log line every N seconds
// when there is none (headless, redirected).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace bsac::engine {

struct ProgressState {
  long long step = 0, total = 0;
  double env_steps_per_second = 0, updates_per_second = 0;
  double last_train_return = NAN, last_eval_return = NAN;
  double elapsed_seconds = 0;
};

class Progress {
 public:
  // verbosity 0: nothing but errors; 1: progress; 2: also every evaluation and checkpoint.
  Progress(std::FILE* out, int verbosity, double log_every_seconds);
  // Force the mode (tests); the default asks isatty(out).
  void set_live(bool live) { live_ = live; }
  bool live() const { return live_; }
  // Called often; draws at most every 0.25 s on a terminal, every log_every seconds otherwise.
  void Update(const ProgressState& s, bool force = false);
  // A message on its own line (the live line is redrawn after it).
  void Message(const std::string& text, int min_verbosity = 1);
  // Ends the live line.
  void Finish();
  static std::string Format(const ProgressState& s);

 private:
  std::FILE* out_;
  int verbosity_;
  double log_every_;
  bool live_ = false;
  bool line_open_ = false;
  double last_draw_ = -1e9;
};

}  // namespace bsac::engine
