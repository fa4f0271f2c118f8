// RAII access to one HDF5 file: groups, typed n-d datasets and attributes by path.
//
// Data flow: caller arrays -> H5File::Write / WriteRows (row blocks, optional chunking, deflate,
//            Fletcher-32 checksums) -> file;  file -> Read (shape checked) / ReadRows -> caller.
// Paths are '/'-separated from the root ("actor/hip/layer0/weight"); parent groups are created
// on demand. Every HDF5 failure becomes an H5Error naming the file, the path inside it and
// HDF5's own innermost message; HDF5's printing to stderr is silenced. Files are written with
// the HDF5 1.8 object formats (readable by h5py, MATLAB, Julia) whose metadata is checksummed,
// and without timestamps, so that the same contents give the same bytes.
// HDF5 is not thread-safe (Debian's serial build): use one H5File per thread at most at a time.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace bsac::io {

// Any failure reading or writing an HDF5 file (the message names file and path).
class H5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class DType { kFloat32, kFloat64, kInt64, kUint8 };
std::string ToString(DType type);  // "float32", ...
template <typename T> constexpr DType DTypeOf();
template <> constexpr DType DTypeOf<float>() { return DType::kFloat32; }
template <> constexpr DType DTypeOf<double>() { return DType::kFloat64; }
template <> constexpr DType DTypeOf<int64_t>() { return DType::kInt64; }
template <> constexpr DType DTypeOf<uint8_t>() { return DType::kUint8; }

using Shape = std::vector<int64_t>;  // {} is a scalar
std::string ToString(const Shape& shape);  // "[3, 4]"

struct DatasetOptions {
  int64_t chunk_rows = 0;   // > 0: chunked in blocks of this many rows (first dimension)
  int deflate = 0;          // 1..9: deflate level (needs chunking; 0: none)
  bool checksum = true;     // Fletcher-32 per chunk (chunked datasets only)
  bool extendable = false;  // first dimension may grow with WriteRows (needs chunking)
};

class H5File {
 public:
  // Creates (truncating) a file for writing.
  static H5File Create(const std::string& path);
  // Opens an existing file, read-only unless `writable`.
  static H5File Open(const std::string& path, bool writable = false);

  H5File(H5File&& other) noexcept;
  H5File& operator=(H5File&& other) noexcept;
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  ~H5File();  // closes; errors on close are swallowed (call Close() to see them)

  const std::string& path() const { return path_; }

  // Groups. CreateGroup creates every missing level.
  void CreateGroup(const std::string& path);
  bool Exists(const std::string& path) const;       // group or dataset
  bool IsDataset(const std::string& path) const;
  // Every dataset below `group`, recursively, as full paths without a leading '/', sorted.
  std::vector<std::string> ListDatasets(const std::string& group = "/") const;
  // Direct children (groups and datasets) of a group, sorted.
  std::vector<std::string> ListChildren(const std::string& group) const;
  void Remove(const std::string& path);             // unlinks a dataset or group

  // Whole datasets. data holds product(shape) elements, row-major.
  void Write(const std::string& path, DType type, const void* data, const Shape& shape,
             const DatasetOptions& options = {});
  template <typename T>
  void Write(const std::string& path, const std::vector<T>& data, const Shape& shape,
             const DatasetOptions& options = {}) {
    CheckCount(path, static_cast<int64_t>(data.size()), shape);
    Write(path, DTypeOf<T>(), data.data(), shape, options);
  }
  // Reads a dataset that must have `type` and exactly `expected` shape.
  void Read(const std::string& path, DType type, void* out, const Shape& expected) const;
  template <typename T>
  std::vector<T> Read(const std::string& path, const Shape& expected) const {
    CheckReadable(path, DTypeOf<T>(), expected);  // before a buffer of the claimed size exists
    std::vector<T> out(static_cast<size_t>(Count(expected)));
    Read(path, DTypeOf<T>(), out.data(), expected);
    return out;
  }
  // Reads a dataset of any shape (returned in *shape).
  template <typename T>
  std::vector<T> ReadAny(const std::string& path, Shape* shape) const {
    *shape = DatasetShape(path);
    return Read<T>(path, *shape);
  }
  Shape DatasetShape(const std::string& path) const;
  DType DatasetType(const std::string& path) const;

  // Row blocks: CreateDataset then WriteRows of [rows x row shape] slices, first dimension.
  void CreateDataset(const std::string& path, DType type, const Shape& shape,
                     const DatasetOptions& options = {});
  void WriteRows(const std::string& path, DType type, const void* data, int64_t first_row,
                 int64_t rows);
  void ReadRows(const std::string& path, DType type, void* out, int64_t first_row,
                int64_t rows) const;

  // Attributes of the root ("/"), a group or a dataset. Setting replaces an existing one.
  void SetString(const std::string& object, const std::string& name, const std::string& value);
  void SetInt(const std::string& object, const std::string& name, int64_t value);
  void SetDouble(const std::string& object, const std::string& name, double value);
  void SetStrings(const std::string& object, const std::string& name,
                  const std::vector<std::string>& values);
  void SetInts(const std::string& object, const std::string& name,
               const std::vector<int64_t>& values);
  bool HasAttribute(const std::string& object, const std::string& name) const;
  std::vector<std::string> ListAttributes(const std::string& object) const;
  // Getters throw H5Error naming object and attribute when it is absent or of another kind.
  std::string GetString(const std::string& object, const std::string& name) const;
  int64_t GetInt(const std::string& object, const std::string& name) const;
  double GetDouble(const std::string& object, const std::string& name) const;
  std::vector<std::string> GetStrings(const std::string& object, const std::string& name) const;
  std::vector<int64_t> GetInts(const std::string& object, const std::string& name) const;

  void Flush();
  // Closes the file; throws H5Error when HDF5 cannot finish writing it.
  void Close();

  static int64_t Count(const Shape& shape);

 private:
  H5File(std::string path, int64_t id) : path_(std::move(path)), id_(id) {}
  void CheckCount(const std::string& path, int64_t count, const Shape& shape) const;
  // Throws unless `path` is a dataset of `type` and shape `expected` whose data the file can
  // hold: more than about 1000x its stored bytes (deflate's limit) is a damaged or forged size.
  void CheckReadable(const std::string& path, DType type, const Shape& expected) const;
  std::string path_;
  int64_t id_ = -1;  // hid_t
};

// Writes `path` atomically: `write` fills a new file created next to it (same folder, name
// ".<name>.tmp-<pid>"), which is flushed, closed, fsync'ed and renamed over `path`. If `write`
// throws or the process dies at any moment, the previous file at `path` is untouched (a killed
// writer may leave its temporary file behind; RemoveStaleTemporaries cleans them).
void AtomicWrite(const std::string& path, const std::function<void(H5File&)>& write);
// Temporary name AtomicWrite uses for `path` in this process.
std::string TemporaryPath(const std::string& path);
// Renames `from` over `to` and fsyncs the folder; throws H5Error on failure.
void CommitRename(const std::string& from, const std::string& to);
// Writes `text` as the whole of `path` the same way (a text file: a run's config.toml, its
// metrics.csv); throws H5Error on failure, leaving the previous file untouched.
void AtomicWriteText(const std::string& path, const std::string& text);
// Removes ".<name>.tmp-<pid>" files of dead writers in `folder`; returns how many.
int RemoveStaleTemporaries(const std::string& folder);

}  // namespace bsac::io
