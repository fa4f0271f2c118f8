// The tables of a grid file that `bsac sweep` and `bsac report` both read: [[reference]] and
// [[comparison]].
#pragma once

#include <string>
#include <vector>

#include <toml++/toml.h>

#include "engine/sweep.h"

namespace bsac::engine {

// The [[comparison]] tables of a parsed grid file, in file order. Each malformed entry (not a
// table, a or b missing or empty, 'comparison' not an array of tables) adds a message, prefixed
// by `where`, to `errors` and is left out. Whether the names are groups is the caller's check.
std::vector<GridComparison> ReadComparisons(const toml::table& grid, const std::string& where,
                                            std::vector<std::string>& errors);
// The [[reference]] tables, in file order, malformed ones reported the same way: each needs env,
// return and one of steps or episodes (integers > 0), and may have label and metric (eval, the
// default at steps; train, the default and the only one at an episode; max-eval).
std::vector<GridReference> ReadReferences(const toml::table& grid, const std::string& where,
                                          std::vector<std::string>& errors);

}  // namespace bsac::engine
