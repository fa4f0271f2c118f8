#include "tests/fuzz/fuzz_support.h"

#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "engine/cli.h"
#include "vecenv/mujoco_version.h"

namespace bsac::fuzz {
namespace fs = std::filesystem;

namespace {

struct Scratch {
  std::string path;
  Scratch() {
    std::string pattern = (fs::temp_directory_path() / "bsac-fuzz-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      std::perror("mkdtemp");
      std::abort();
    }
    path = pattern;
  }
  ~Scratch() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void Cli(const std::vector<std::string>& args) {
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = engine::RunCli(static_cast<int>(argv.size()), argv.data(),
                                  vecenv::CurrentMujocoVersion(), out, err);
  if (code != 0) {
    std::cerr << "fuzz seed command failed (" << code << "): " << err.str() << out.str();
    std::abort();
  }
}

// The groups, datasets and attributes of an HDF5 file, by path.
struct Inventory {
  std::vector<std::string> objects;  // "/" first
  std::vector<std::string> datasets;
  std::vector<std::pair<std::string, std::string>> attributes;  // (object, name)
};

herr_t CollectAttribute(hid_t, const char* name, const H5A_info_t*, void* data) {
  auto* out = static_cast<std::vector<std::string>*>(data);
  out->push_back(name);
  return 0;
}

void Walk(hid_t file, const std::string& path, Inventory& inv, int depth) {
  const hid_t obj = H5Oopen(file, path.c_str(), H5P_DEFAULT);
  if (obj < 0) return;
  inv.objects.push_back(path);
  std::vector<std::string> names;
  hsize_t idx = 0;
  H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, CollectAttribute, &names);
  for (const auto& n : names) inv.attributes.emplace_back(path, n);
  if (H5Iget_type(obj) == H5I_DATASET) inv.datasets.push_back(path);
  if (H5Iget_type(obj) == H5I_GROUP && depth < 8) {
    H5G_info_t info;
    if (H5Gget_info(obj, &info) >= 0) {
      for (hsize_t i = 0; i < info.nlinks; ++i) {
        char name[512];
        if (H5Lget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                               H5P_DEFAULT) < 0) {
          continue;
        }
        Walk(file, (path == "/" ? "/" : path + "/") + name, inv, depth + 1);
      }
    }
  }
  H5Oclose(obj);
}

template <typename T>
const T& Pick(FuzzedDataProvider& in, const std::vector<T>& items) {
  return items[in.ConsumeIntegralInRange<size_t>(0, items.size() - 1)];
}

// A datatype the loaders meet in real files and a few they must refuse.
hid_t PickType(FuzzedDataProvider& in, bool* is_string) {
  *is_string = false;
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0: return H5Tcopy(H5T_NATIVE_FLOAT);
    case 1: return H5Tcopy(H5T_NATIVE_DOUBLE);
    case 2: return H5Tcopy(H5T_NATIVE_INT64);
    case 3: return H5Tcopy(H5T_NATIVE_UINT8);
    case 4: return H5Tcopy(H5T_NATIVE_INT32);
    case 5: return H5Tcopy(H5T_STD_I64BE);
    case 6: {
      const hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, H5T_VARIABLE);
      *is_string = true;
      return t;
    }
    default: {
      const hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, in.ConsumeIntegralInRange<size_t>(1, 64));
      return t;
    }
  }
}

// A space of rank 0..3 with small dimensions (0 included).
hid_t PickSpace(FuzzedDataProvider& in, hsize_t* count) {
  const int rank = in.ConsumeIntegralInRange(0, 3);
  if (rank == 0) {
    *count = 1;
    return H5Screate(H5S_SCALAR);
  }
  hsize_t dims[3];
  *count = 1;
  for (int i = 0; i < rank; ++i) {
    dims[i] = in.ConsumeIntegralInRange<hsize_t>(0, 40);
    *count *= dims[i];
  }
  return H5Screate_simple(rank, dims, nullptr);
}

// Fills a buffer for `count` elements of `type` from the input (strings: one each).
void WriteValues(FuzzedDataProvider& in, hid_t type, bool is_string, hsize_t count,
                 const std::function<herr_t(hid_t, const void*)>& write) {
  if (is_string) {
    std::vector<std::string> texts;
    std::vector<const char*> ptrs;
    for (hsize_t i = 0; i < count; ++i) texts.push_back(in.ConsumeRandomLengthString(80));
    for (const auto& t : texts) ptrs.push_back(t.c_str());
    write(type, ptrs.data());
    return;
  }
  const size_t bytes = H5Tget_size(type) * count;
  std::vector<uint8_t> buffer = in.ConsumeBytes<uint8_t>(bytes);
  buffer.resize(bytes, 0);
  write(type, buffer.data());
}

void ReplaceAttribute(hid_t file, FuzzedDataProvider& in, const std::string& object,
                      const std::string& name) {
  const hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
  if (obj < 0) return;
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  bool is_string = false;
  hid_t type;
  hid_t space;
  hsize_t count = 1;
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0: {  // a number the loaders may take at face value: huge, negative, NaN
      type = H5Tcopy(H5T_NATIVE_INT64);
      space = H5Screate(H5S_SCALAR);
      const int64_t v = in.ConsumeBool() ? in.ConsumeIntegral<int64_t>()
                                         : in.ConsumeIntegralInRange<int64_t>(-3, 3000);
      const hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
      if (a >= 0) H5Awrite(a, type, &v), H5Aclose(a);
      break;
    }
    case 1: {
      type = H5Tcopy(H5T_NATIVE_DOUBLE);
      space = H5Screate(H5S_SCALAR);
      const double choices[] = {std::nan(""), std::numeric_limits<double>::infinity(), -1.0,
                                0.0, 1e300, in.ConsumeFloatingPoint<double>()};
      const double v = choices[in.ConsumeIntegralInRange(0, 5)];
      const hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
      if (a >= 0) H5Awrite(a, type, &v), H5Aclose(a);
      break;
    }
    default: {  // any type and shape, strings included
      type = PickType(in, &is_string);
      space = PickSpace(in, &count);
      const hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
      if (a >= 0) {
        WriteValues(in, type, is_string, count,
                    [&](hid_t t, const void* d) { return H5Awrite(a, t, d); });
        H5Aclose(a);
      }
      break;
    }
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Oclose(obj);
}

void ReplaceDataset(hid_t file, FuzzedDataProvider& in, const std::string& path) {
  H5Ldelete(file, path.c_str(), H5P_DEFAULT);
  bool is_string = false;
  hsize_t count = 1;
  const hid_t type = PickType(in, &is_string);
  const hid_t space = PickSpace(in, &count);
  const hid_t d = H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT);
  if (d >= 0) {
    if (in.ConsumeBool()) {  // else leave it unwritten: fill values only
      WriteValues(in, type, is_string, count, [&](hid_t t, const void* data) {
        return H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
      });
    }
    H5Dclose(d);
  }
  H5Sclose(space);
  H5Tclose(type);
}

// Overwrites elements of a numeric dataset in place, keeping its type and shape.
void OverwriteValues(hid_t file, FuzzedDataProvider& in, const std::string& path) {
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (d < 0) return;
  const hid_t type = H5Dget_type(d);
  const hid_t space = H5Dget_space(d);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  const H5T_class_t cls = H5Tget_class(type);
  if (n > 0 && n < (1 << 22) && (cls == H5T_FLOAT || cls == H5T_INTEGER)) {
    const hid_t mem = H5Tget_native_type(type, H5T_DIR_ASCEND);
    const size_t size = H5Tget_size(mem);
    std::vector<uint8_t> data(size * static_cast<size_t>(n));
    if (H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0) {
      const int edits = in.ConsumeIntegralInRange(1, 8);
      for (int e = 0; e < edits; ++e) {
        const size_t i = in.ConsumeIntegralInRange<size_t>(0, static_cast<size_t>(n) - 1);
        uint8_t* elem = data.data() + i * size;
        if (cls == H5T_FLOAT && size == 4 && in.ConsumeBool()) {
          const float v[] = {std::nanf(""), std::numeric_limits<float>::infinity(), 1e30f};
          std::memcpy(elem, &v[in.ConsumeIntegralInRange(0, 2)], 4);
        } else if (cls == H5T_FLOAT && size == 8 && in.ConsumeBool()) {
          const double v = std::nan("");
          std::memcpy(elem, &v, 8);
        } else {
          for (size_t b = 0; b < size; ++b) elem[b] = in.ConsumeIntegral<uint8_t>();
        }
      }
      H5Dwrite(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
    }
    H5Tclose(mem);
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(d);
}

void EditThroughHdf5(const std::string& path, FuzzedDataProvider& in) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) return;
  Inventory inv;
  Walk(file, "/", inv, 0);
  const int ops = in.ConsumeIntegralInRange(1, 6);
  for (int op = 0; op < ops && in.remaining_bytes() > 0; ++op) {
    switch (in.ConsumeIntegralInRange(0, 6)) {
      case 0:  // remove an object
        if (inv.objects.size() > 1) {
          H5Ldelete(file, inv.objects[in.ConsumeIntegralInRange<size_t>(1, inv.objects.size() - 1)]
                              .c_str(), H5P_DEFAULT);
        }
        break;
      case 1:  // remove an attribute
        if (!inv.attributes.empty()) {
          const auto& [object, name] = Pick(in, inv.attributes);
          H5Adelete_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT);
        }
        break;
      case 2:  // rewrite an attribute
        if (!inv.attributes.empty()) {
          const auto [object, name] = Pick(in, inv.attributes);
          ReplaceAttribute(file, in, object, name);
        }
        break;
      case 3:  // a dataset with another type, shape or content
        if (!inv.datasets.empty()) ReplaceDataset(file, in, Pick(in, inv.datasets));
        break;
      case 4:  // values overwritten in place
        if (!inv.datasets.empty()) OverwriteValues(file, in, Pick(in, inv.datasets));
        break;
      case 5:  // an object moved over another's name
        if (inv.objects.size() > 2) {
          const std::string& from = inv.objects[in.ConsumeIntegralInRange<size_t>(1, inv.objects.size() - 1)];
          const std::string& to = inv.objects[in.ConsumeIntegralInRange<size_t>(1, inv.objects.size() - 1)];
          if (from != to && to.rfind(from, 0) != 0) {
            H5Ldelete(file, to.c_str(), H5P_DEFAULT);
            H5Lmove(file, from.c_str(), file, to.c_str(), H5P_DEFAULT, H5P_DEFAULT);
          }
        }
        break;
      default: {  // an attribute that was not there
        const std::string& object = Pick(in, inv.objects);
        ReplaceAttribute(file, in, object, in.ConsumeRandomLengthString(24));
        break;
      }
    }
  }
  H5Fclose(file);
}

}  // namespace

const std::string& ScratchDir() {
  static const Scratch scratch;
  return scratch.path;
}

std::string WriteScratch(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) {
    std::cerr << "cannot write " << path << "\n";
    std::abort();
  }
  return path;
}

const SeedFiles& Seeds() {
  static const SeedFiles seeds = [] {
    const std::string run = ScratchDir() + "/seed-run";
    Cli({"bsac", "train", "--env", "Hopper-v2", "--steps", "300", "--random-steps", "100",
         "--hidden", "16", "--batch", "16", "--replay", "1000", "--eval-every", "300",
         "--eval-episodes", "0", "--threads", "1", "--quiet", "--out", run});
    SeedFiles s;
    s.checkpoint = run + "/checkpoints/checkpoint-300.h5";
    s.replay = run + "/checkpoints/replay-300.h5";
    s.rollout = ScratchDir() + "/seed-rollout.h5";
    Cli({"bsac", "rollout", "--checkpoint", s.checkpoint, "--steps", "50", "--out", s.rollout});
    for (const auto* p : {&s.checkpoint, &s.replay, &s.rollout}) {
      if (!fs::exists(*p)) {
        std::cerr << "fuzz seed file missing: " << *p << "\n";
        std::abort();
      }
    }
    return s;
  }();
  return seeds;
}

std::string DamagedCopy(const std::string& seed, const std::string& name, const uint8_t* data,
                        size_t size) {
  FuzzedDataProvider in(data, size);
  const int mode = in.ConsumeIntegralInRange(0, 2);
  if (mode == 0) {
    const std::vector<uint8_t> bytes = in.ConsumeRemainingBytes<uint8_t>();
    return WriteScratch(name, bytes.data(), bytes.size());
  }
  std::string bytes = ReadBytes(seed);
  if (mode == 1) {
    if (in.ConsumeBool()) bytes.resize(in.ConsumeIntegralInRange<size_t>(0, bytes.size()));
    while (in.remaining_bytes() >= 5 && !bytes.empty()) {
      const size_t at = in.ConsumeIntegral<uint32_t>() % bytes.size();
      bytes[at] = static_cast<char>(in.ConsumeIntegral<uint8_t>());
    }
    return WriteScratch(name, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  }
  const std::string path =
      WriteScratch(name, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  EditThroughHdf5(path, in);
  return path;
}

}  // namespace bsac::fuzz
