#include "algo/registry.h"

#include <stdexcept>

namespace bsac::algo {
namespace {

std::vector<Algorithm>& Table() {
  static std::vector<Algorithm> table = {BsacAlgorithm(), Td3Algorithm(), DdpgAlgorithm(), PpoAlgorithm()};
  return table;
}

}  // namespace

const std::vector<Algorithm>& Algorithms() { return Table(); }

const Algorithm& FindAlgorithm(const std::string& name) {
  std::string known;
  for (const auto& a : Table()) {
    if (a.name == name) return a;
    known += (known.empty() ? "" : ", ") + a.name;
  }
  throw std::invalid_argument("unknown algorithm '" + name + "'; known: " + known);
}

std::string BudgetBound(const std::string& name, const Settings& settings) {
  const Algorithm& a = FindAlgorithm(name);
  return a.budget_bound ? a.budget_bound(settings) : std::string();
}

void RegisterAlgorithm(Algorithm algorithm) {
  for (auto& a : Table()) {
    if (a.name == algorithm.name) {
      a = std::move(algorithm);
      return;
    }
  }
  Table().push_back(std::move(algorithm));
}

}  // namespace bsac::algo
