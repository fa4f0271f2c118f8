#include "io/h5_file.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace bsac::io {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test, removed afterwards.
class H5FileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("bsac_h5_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST_F(H5FileTest, DatasetsAndAttributesRoundTrip) {
  const std::string path = Path("a.h5");
  std::vector<float> f(3 * 5);
  for (size_t i = 0; i < f.size(); ++i) f[i] = 0.25f * i - 1;
  std::vector<double> d = {1.5, -2.25};
  std::vector<int64_t> n = {-(int64_t{1} << 40), 7, 9};
  std::vector<uint8_t> u = {0, 1, 255};
  std::vector<float> big(300 * 40);  // above the compact-layout size: chunked, checksummed
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<float>(i % 977) * 1e-3f;
  {
    H5File file = H5File::Create(path);
    file.Write("net/layer0/weight", f, {3, 5});
    file.Write("net/layer0/bias", d, {2});
    file.Write("counts", n, {3});
    file.Write("bytes", u, {3});
    file.Write("big", big, {300, 40}, {.chunk_rows = 64, .deflate = 4});
    file.Write("scalar", std::vector<int64_t>{42}, {});
    file.Write("empty", std::vector<float>{}, {0, 4});
    file.SetString("/", "format", "test");
    file.SetInt("/", "version", -3);
    file.SetDouble("net", "lr", 3e-4);
    file.SetStrings("net/layer0/weight", "inputs", {"obs[0:3]", "action[1] (from hip)"});
    file.SetInts("net/layer0", "actions", {0, 2});
    file.SetInts("net/layer0", "none", {});
    file.SetStrings("net/layer0", "no_strings", {});
    file.SetString("/", "format", "replaced");  // replaces
    file.Close();
  }
  H5File file = H5File::Open(path);
  EXPECT_EQ(file.Read<float>("net/layer0/weight", {3, 5}), f);
  EXPECT_EQ(file.Read<double>("/net/layer0/bias", {2}), d);
  EXPECT_EQ(file.Read<int64_t>("counts", {3}), n);
  EXPECT_EQ(file.Read<uint8_t>("bytes", {3}), u);
  EXPECT_EQ(file.Read<float>("big", {300, 40}), big);
  EXPECT_EQ(file.Read<int64_t>("scalar", {}), std::vector<int64_t>{42});
  EXPECT_TRUE(file.Read<float>("empty", {0, 4}).empty());
  EXPECT_EQ(file.GetString("/", "format"), "replaced");
  EXPECT_EQ(file.GetInt("/", "version"), -3);
  EXPECT_EQ(file.GetDouble("net", "lr"), 3e-4);
  EXPECT_EQ(file.GetStrings("net/layer0/weight", "inputs"),
            (std::vector<std::string>{"obs[0:3]", "action[1] (from hip)"}));
  EXPECT_EQ(file.GetInts("net/layer0", "actions"), (std::vector<int64_t>{0, 2}));
  EXPECT_TRUE(file.GetInts("net/layer0", "none").empty());
  EXPECT_TRUE(file.GetStrings("net/layer0", "no_strings").empty());
  EXPECT_EQ(file.ListDatasets(), (std::vector<std::string>{"big", "bytes", "counts", "empty",
                                                            "net/layer0/bias", "net/layer0/weight",
                                                            "scalar"}));
  EXPECT_EQ(file.ListDatasets("net"),
            (std::vector<std::string>{"net/layer0/bias", "net/layer0/weight"}));
  EXPECT_EQ(file.ListChildren("net/layer0"), (std::vector<std::string>{"bias", "weight"}));
  EXPECT_EQ(file.ListAttributes("/"), (std::vector<std::string>{"format", "version"}));
  EXPECT_EQ(file.DatasetShape("big"), (Shape{300, 40}));
  EXPECT_EQ(file.DatasetType("bytes"), DType::kUint8);
  EXPECT_TRUE(file.Exists("net/layer0"));
  EXPECT_FALSE(file.Exists("net/nothing/deeper"));
  EXPECT_TRUE(file.IsDataset("counts"));
  EXPECT_FALSE(file.IsDataset("net"));
  EXPECT_TRUE(file.HasAttribute("net", "lr"));
  EXPECT_FALSE(file.HasAttribute("net", "nope"));
  EXPECT_FALSE(file.HasAttribute("no/such", "nope"));
}

// Expects `fn` to throw H5Error whose message contains every one of `parts`.
template <typename Fn>
void ExpectError(Fn fn, std::vector<std::string> parts) {
  try {
    fn();
    ADD_FAILURE() << "no error; expected one mentioning " << parts[0];
  } catch (const H5Error& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST_F(H5FileTest, ErrorsNameTheFileAndThePath) {
  const std::string path = Path("b.h5");
  {
    H5File file = H5File::Create(path);
    file.Write("g/x", std::vector<float>{1, 2, 3, 4}, {2, 2});
    file.SetInt("g", "n", 1);
    ExpectError([&] { file.Write("g/x", std::vector<float>{1}, {1}); }, {"already exists", "/g/x"});
    ExpectError([&] { file.Write("g/y", std::vector<float>{1, 2}, {3}); }, {"/g/y", "2 elements"});
  }
  H5File file = H5File::Open(path);
  ExpectError([&] { file.Read<float>("g/x", {4}); }, {"/g/x", "[2, 2]", "expected [4]", path});
  ExpectError([&] { file.Read<double>("g/x", {2, 2}); }, {"/g/x", "float32", "expected float64"});
  ExpectError([&] { file.Read<float>("g/missing", {1}); }, {"missing dataset", "/g/missing", path});
  ExpectError([&] { file.GetString("g", "n"); }, {"'n'", "/g", "expected a string"});
  ExpectError([&] { file.GetInt("g", "absent"); }, {"missing attribute", "'absent'"});
  ExpectError([&] { file.ReadRows("g/x", DType::kFloat32, nullptr, 1, 5); }, {"outside", "/g/x"});
  ExpectError([] { H5File::Open("/nonexistent/x.h5"); }, {"no such file", "/nonexistent/x.h5"});
  const std::string text = Path("text.h5");
  std::ofstream(text) << "not hdf5 at all";
  ExpectError([&] { H5File::Open(text); }, {"not an HDF5 file", text});
  ExpectError([&] { H5File::Create(Path("no/such/folder/c.h5")); }, {"cannot create", "folder"});
}

TEST_F(H5FileTest, RowBlocksAndExtendableDatasets) {
  const std::string path = Path("rows.h5");
  {
    H5File file = H5File::Create(path);
    file.CreateDataset("fixed", DType::kFloat64, {10, 3}, {.chunk_rows = 4, .deflate = 1});
    for (int first = 0; first < 10; first += 4) {
      const int rows = std::min(4, 10 - first);
      std::vector<double> block(rows * 3);
      for (int i = 0; i < rows * 3; ++i) block[i] = first * 3 + i;
      file.WriteRows("fixed", DType::kFloat64, block.data(), first, rows);
    }
    file.CreateDataset("grow", DType::kInt64, {0}, {.chunk_rows = 2, .extendable = true});
    for (int64_t i = 0; i < 5; ++i) file.WriteRows("grow", DType::kInt64, &i, i, 1);
    const double one = 1;
    ExpectError([&] { file.WriteRows("fixed", DType::kFloat64, &one, 10, 1); }, {"outside"});
  }
  H5File file = H5File::Open(path);
  std::vector<double> all = file.Read<double>("fixed", {10, 3});
  for (int i = 0; i < 30; ++i) EXPECT_EQ(all[i], i);
  std::vector<double> mid(2 * 3);
  file.ReadRows("fixed", DType::kFloat64, mid.data(), 5, 2);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(mid[i], 15 + i);
  EXPECT_EQ(file.Read<int64_t>("grow", {5}), (std::vector<int64_t>{0, 1, 2, 3, 4}));
}

// Found by fuzz_rollout: one damaged byte in a chunk's size field of the chunk index made HDF5
// allocate 4 GB when the dataset was read. The size field is found in the file's bytes from
// where HDF5 says the chunk lies, as the key of its version-1 B-tree entry: size (4 bytes),
// filter mask (4), rank + 1 offsets (8 each, all 0 for the first chunk), then the address.
TEST_F(H5FileTest, DamagedChunkSizeIsRefusedBeforeReading) {
  const std::string path = Path("chunked.h5");
  {
    H5File file = H5File::Create(path);
    file.CreateDataset("reward", DType::kFloat64, {0, 2},
                       {.chunk_rows = 64, .deflate = 4, .extendable = true});
    std::vector<double> rows(50 * 2);
    for (size_t i = 0; i < rows.size(); ++i) rows[i] = 0.25 * static_cast<double>(i);
    file.WriteRows("reward", DType::kFloat64, rows.data(), 0, 50);
  }
  haddr_t address = 0;
  hsize_t stored = 0;
  unsigned mask = 0;
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t ds = H5Dopen2(f, "/reward", H5P_DEFAULT);
    const hid_t space = H5Dget_space(ds);
    hsize_t offset[2];
    const herr_t found = H5Dget_chunk_info(ds, space, 0, offset, &mask, &address, &stored);
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(f);
    ASSERT_GE(found, 0);
  }
  std::string key(4 + 4 + 3 * 8 + 8, '\0');
  const uint32_t size32 = static_cast<uint32_t>(stored);
  const uint64_t address64 = address;
  std::memcpy(key.data(), &size32, 4);
  std::memcpy(key.data() + 4, &mask, 4);
  std::memcpy(key.data() + 32, &address64, 8);
  std::string bytes = ReadBytes(path);
  const size_t at = bytes.find(key);
  ASSERT_NE(at, std::string::npos) << "no chunk key for " << stored << " bytes at " << address;
  ASSERT_EQ(bytes.find(key, at + 1), std::string::npos);
  const uint32_t forged = 0xfc0009a4;
  std::memcpy(bytes.data() + at, &forged, 4);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;

  H5File file = H5File::Open(path);
  ExpectError([&] { file.Read<double>("reward", {50, 2}); },
              {"'/reward'", "claims to store 4227860900 bytes", "damaged chunk index"});
  std::vector<double> two(4);
  ExpectError([&] { file.ReadRows("reward", DType::kFloat64, two.data(), 10, 2); },
              {"'/reward'", "claims to store 4227860900 bytes"});
}

TEST_F(H5FileTest, SameContentsGiveTheSameBytes) {
  const auto write = [&](const std::string& path) {
    H5File file = H5File::Create(path);
    file.Write("a/b", std::vector<float>(5000, 0.5f), {50, 100});
    file.SetString("a", "note", "hello");
    file.Close();
  };
  write(Path("one.h5"));
  sleep(1);  // would change a timestamp, if any were stored
  write(Path("two.h5"));
  const std::string one = ReadBytes(Path("one.h5")), two = ReadBytes(Path("two.h5"));
  ASSERT_EQ(one.size(), two.size());
  const auto diff = std::mismatch(one.begin(), one.end(), two.begin());
  EXPECT_TRUE(diff.first == one.end()) << "first difference at byte " << diff.first - one.begin();
}

TEST_F(H5FileTest, AtomicWriteKeepsThePreviousFileOnFailure) {
  const std::string path = Path("ckpt.h5");
  AtomicWrite(path, [](H5File& f) { f.SetInt("/", "generation", 1); });
  EXPECT_THROW(AtomicWrite(path,
                           [](H5File& f) {
                             f.SetInt("/", "generation", 2);
                             throw std::runtime_error("writer failed");
                           }),
               std::runtime_error);
  EXPECT_EQ(H5File::Open(path).GetInt("/", "generation"), 1);
  EXPECT_FALSE(fs::exists(TemporaryPath(path)));
  AtomicWrite(path, [](H5File& f) { f.SetInt("/", "generation", 3); });
  EXPECT_EQ(H5File::Open(path).GetInt("/", "generation"), 3);
  // Only the committed file is in the folder.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(H5FileTest, StaleTemporariesOfDeadWritersAreRemoved) {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  const std::string dead = Path(".x.h5.tmp-" + std::to_string(child));
  const std::string mine = TemporaryPath(Path("y.h5"));
  std::ofstream(dead) << "partial";
  std::ofstream(mine) << "in progress";
  EXPECT_EQ(RemoveStaleTemporaries(dir_.string()), 1);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(mine));
}

}  // namespace
}  // namespace bsac::io
