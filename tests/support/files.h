// Test support: fresh temporary folders and a checkpoint's float tensors by path, for tests that
// compare runs bit for bit.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "io/h5_file.h"

namespace bsac::testing {

// ::testing::TempDir()/name, removed if it exists (not created).
inline std::filesystem::path FreshDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(dir);
  return dir;
}

// The whole of a text file ("" when it cannot be read).
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every float32 dataset of an HDF5 file (parameters, targets, moments), by path.
inline std::map<std::string, std::vector<float>> FloatDatasets(const std::string& file) {
  const io::H5File f = io::H5File::Open(file);
  std::map<std::string, std::vector<float>> out;
  for (const auto& path : f.ListDatasets()) {
    if (f.DatasetType(path) != io::DType::kFloat32) continue;
    io::Shape shape;
    out[path] = f.ReadAny<float>(path, &shape);
  }
  return out;
}

// Every float32, float64 and int64 dataset (as doubles, which hold them exactly), by path: the
// networks and a learner's other state (normalisation statistics, a partial rollout).
inline std::map<std::string, std::vector<double>> NumberDatasets(const std::string& file) {
  const io::H5File f = io::H5File::Open(file);
  std::map<std::string, std::vector<double>> out;
  for (const auto& path : f.ListDatasets()) {
    io::Shape shape;
    switch (f.DatasetType(path)) {
      case io::DType::kFloat32: {
        const auto v = f.ReadAny<float>(path, &shape);
        out[path].assign(v.begin(), v.end());
        break;
      }
      case io::DType::kFloat64:
        out[path] = f.ReadAny<double>(path, &shape);
        break;
      case io::DType::kInt64: {
        const auto v = f.ReadAny<int64_t>(path, &shape);
        out[path].assign(v.begin(), v.end());
        break;
      }
      default:
        break;
    }
  }
  return out;
}

}  // namespace bsac::testing
