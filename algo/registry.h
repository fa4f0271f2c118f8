// The algorithms the engine can train, by name (`bsac train --algo NAME`). Adding one is one
// folder of algo code plus one Algorithm entry in registry.cc; the engine reaches a learner only
// through this entry and the Learner interface.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "algo/settings.h"

namespace bsac::algo {

struct Algorithm {
  std::string name;     // --algo value
  std::string summary;  // one line for --help
  // Settings at their defaults.
  std::function<std::unique_ptr<Settings>()> defaults;
  // A short label of the settings for curve legends and the start message ("hopper-3p").
  std::function<std::string(const Settings&)> label;
  // Checks the settings against the task (e.g. a BSN against the action count) without building
  // anything; throws std::invalid_argument with what to change.
  std::function<void(const Settings&, const LearnerContext&)> check;
  std::function<std::unique_ptr<Learner>(const Settings&, const LearnerContext&)> create;
  // Why a run with these settings depends on its planned env steps (a learning-rate schedule
  // over the whole run), so that it cannot be given another budget once begun; "" or null when
  // a longer or shorter budget leaves every step before it as it was.
  std::function<std::string(const Settings&)> budget_bound;
};

// Every registered algorithm, the built-in ones first.
const std::vector<Algorithm>& Algorithms();
// Throws std::invalid_argument listing the known names.
const Algorithm& FindAlgorithm(const std::string& name);
// Why runs of algorithm `name` with `settings` cannot change their budget once begun
// (Algorithm::budget_bound), or "".
std::string BudgetBound(const std::string& name, const Settings& settings);
// Adds an algorithm (tests, extensions); a name already registered is replaced.
void RegisterAlgorithm(Algorithm algorithm);

// The built-in entries (defined next to each algorithm's code).
Algorithm BsacAlgorithm();
Algorithm Td3Algorithm();
Algorithm DdpgAlgorithm();
Algorithm PpoAlgorithm();

}  // namespace bsac::algo
