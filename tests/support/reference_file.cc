#include "tests/support/reference_file.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace bsac::testing {

const std::vector<double>& ReferenceCase::operator[](const std::string& name) const {
  const auto it = tensors.find(name);
  if (it == tensors.end()) throw std::runtime_error("reference lacks " + name);
  return it->second;
}

std::vector<ReferenceCase> ReadReferenceFile(const std::string& path, const std::string& format,
                                             int fields) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string header;
  std::getline(in, header);
  if (header.find("format: " + format) == std::string::npos) {
    throw std::runtime_error(path + ": not a " + format + " file");
  }
  std::vector<ReferenceCase> cases;
  std::string word;
  while (in >> word) {
    if (word[0] == '#') {
      std::getline(in, word);
    } else if (word == "case") {
      std::string line;
      std::getline(in, line);
      std::istringstream words(line);
      ReferenceCase c;
      for (std::string w; words >> w;) c.fields.push_back(w);
      if (static_cast<int>(c.fields.size()) != fields) {
        throw std::runtime_error(path + ": a case line with " + std::to_string(c.fields.size()) +
                                 " fields, expected " + std::to_string(fields));
      }
      cases.push_back(std::move(c));
    } else if (word == "tensor") {
      if (cases.empty()) throw std::runtime_error(path + ": a tensor before the first case");
      std::string name;
      size_t n = 0;
      in >> name >> n;
      std::vector<double> v(n);
      for (auto& x : v) in >> x;
      if (!in) throw std::runtime_error(path + ": tensor " + name + " is cut short");
      cases.back().tensors[name] = std::move(v);
    } else if (word != "end") {
      throw std::runtime_error(path + ": unexpected token " + word);
    }
  }
  return cases;
}

}  // namespace bsac::testing
