// The reference files that tests/reference/*.py write with PyTorch (float64): a first line
// naming the format, then for each case `case <fields...>`, its tensors as `tensor <name> <n>`
// followed by n numbers, and `end`. Lines starting with `#` after the first are comments.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace bsac::testing {

struct ReferenceCase {
  std::vector<std::string> fields;  // the words after `case`
  std::map<std::string, std::vector<double>> tensors;
  // The tensor `name`; throws std::runtime_error naming it when the case lacks it.
  const std::vector<double>& operator[](const std::string& name) const;
};

// Every case of `path`. Throws std::runtime_error when the file cannot be read, its first line
// does not contain "format: <format>", a case line has other than `fields` words, or a token is
// unexpected.
std::vector<ReferenceCase> ReadReferenceFile(const std::string& path, const std::string& format,
                                             int fields);

}  // namespace bsac::testing
