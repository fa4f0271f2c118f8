// `bsac sweep`: a grid of training runs (base settings x axes x named variants), run N at a time
// as child `bsac train` / `bsac resume` processes with one thread each, continued when the same
// command is given again, and split deterministically over machines with --shard i/N.
//
// Data flow: GRID.toml -> ReadGrid (every run's RunConfig, every error of the grid at once) ->
//            DIR/grid.toml (the resolved runs) -> per run: DIR/<name>/ (a run folder),
//            DIR/.sweep/<name>.toml (its config), .log (its output), .failed (its error).
// A run's state is read from its folder: done (a checkpoint at its last step), interrupted at
// step k (an earlier checkpoint), failed (.failed), running (a live process in .sweep/<name>.pid),
// pending (nothing yet); a pending run is recorded when a --recorded folder holds a finished
// record of it (RECORDS/<name>/config.toml with the grid's settings, metrics.csv to the end).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "engine/config.h"

namespace bsac::engine {

struct GridRun {
  std::string name;       // stable and readable: <variant>_<key>=<value>_..._seed=<s>
  std::string variant;    // "" when the grid has no variants
  RunConfig config;       // resolved, out = DIR/name, validated against the task
};

// A published figure the report sets beside the runs: for `env` at `steps` env steps, or at
// training episode `episodes` (the other 0). `metric` says which of ours it is: "eval" (the
// score, mean of the last 5 deterministic evaluations), "train" (the average of the last 100
// training episodes; the only metric at an episode) or "max-eval" (the best evaluation of the
// mean curve over seeds).
struct GridReference {
  std::string env, label, metric = "eval";
  int64_t steps = 0, episodes = 0;
  double value = 0;
};

// Two groups of the grid that the report compares (group: the run name without its seed).
struct GridComparison {
  std::string a, b, label;
};

struct Grid {
  std::vector<GridRun> runs;
  std::vector<GridReference> references;
  std::vector<GridComparison> comparisons;
  std::string resolved_toml;  // what DIR/grid.toml holds
};

// Reads a grid file (format: docs/sweep.md) for the sweep folder `out`. Runs are ordered seed
// first (all runs of the first seed, then the next), then by variant and the other axes, so
// that an interrupted sweep has seeds of every configuration early. Throws
// std::invalid_argument listing every error of the grid (unknown keys, invalid values, a BSN
// that does not fit its task, two runs with one name).
Grid ReadGrid(const std::string& path, const std::string& out);

struct SweepOptions {
  std::string grid;
  std::string out;
  int jobs = 0;                 // runs at once; 0: one per core
  bool list = false;            // print the runs and their states, run nothing
  bool retry_failed = false;    // run failed runs again
  int shard_index = 0, shard_count = 1;  // --shard i/N: this process takes runs k % N == i
  // --runs: only runs whose name matches one of these shell patterns (fnmatch: *, ?, [...]);
  // empty: every run. A pattern that matches no run of the grid is an error.
  std::vector<std::string> runs;
  std::string program;          // the bsac executable for the child runs (default: this one)
  // Folders of records (experiments/record.sh): a pending run finished in one is not run again.
  std::vector<std::string> recorded;
};

// Parses "i/N" (0 <= i < N); throws std::invalid_argument.
void ParseShard(const std::string& text, SweepOptions& options);

// Runs (or lists) the sweep. Returns 0 when every run of the shard is done or was stopped by a
// signal with a checkpoint, 1 when some failed (each reported with its log), 2 for a bad grid.
int RunSweep(const SweepOptions& options, std::ostream& out, std::ostream& err);

}  // namespace bsac::engine
