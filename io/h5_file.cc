#include "io/h5_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>

namespace bsac::io {
namespace {

// Turns off HDF5's printing of error stacks (we report them in exceptions instead).
void SilenceHdf5() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

herr_t CollectError(unsigned /*n*/, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::vector<std::string>*>(data);
  out->push_back(err->desc != nullptr ? err->desc : "");
  return 0;
}

// HDF5's innermost (most specific) and outermost messages of the current error stack; clears it.
std::string TakeHdf5Error() {
  std::vector<std::string> messages;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, CollectError, &messages);
  H5Eclear2(H5E_DEFAULT);
  if (messages.empty()) return "";
  if (messages.size() == 1 || messages.front() == messages.back()) return messages.front();
  return messages.back() + ": " + messages.front();
}

// Closes an HDF5 handle of any kind on scope exit.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    std::swap(id_, o.id_);
    return *this;
  }
  ~Handle() {
    if (id_ >= 0) H5Idec_ref(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
};

std::string Normalize(const std::string& path) {
  std::string p;
  for (size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '/' && (p.empty() || p.back() == '/')) continue;
    p += path[i];
  }
  while (!p.empty() && p.back() == '/') p.pop_back();
  return p;  // "" is the root
}

std::string ForHdf5(const std::string& path) {
  const std::string p = Normalize(path);
  return p.empty() ? std::string("/") : "/" + p;
}

hid_t MemType(DType type) {
  switch (type) {
    case DType::kFloat32: return H5T_NATIVE_FLOAT;
    case DType::kFloat64: return H5T_NATIVE_DOUBLE;
    case DType::kInt64: return H5T_NATIVE_INT64;
    case DType::kUint8: return H5T_NATIVE_UINT8;
  }
  return -1;
}

hid_t FileType(DType type) {
  switch (type) {
    case DType::kFloat32: return H5T_IEEE_F32LE;
    case DType::kFloat64: return H5T_IEEE_F64LE;
    case DType::kInt64: return H5T_STD_I64LE;
    case DType::kUint8: return H5T_STD_U8LE;
  }
  return -1;
}

size_t ElementSize(DType type) {
  switch (type) {
    case DType::kFloat32: return 4;
    case DType::kFloat64: return 8;
    case DType::kInt64: return 8;
    case DType::kUint8: return 1;
  }
  return 0;
}

// Constants of hdf5.h are function calls (library initialisation), hence no static tables.
bool SameKind(hid_t file_type, DType type) {
  const H5T_class_t cls = H5Tget_class(file_type);
  const size_t size = H5Tget_size(file_type);
  switch (type) {
    case DType::kFloat32: return cls == H5T_FLOAT && size == 4;
    case DType::kFloat64: return cls == H5T_FLOAT && size == 8;
    case DType::kInt64: return cls == H5T_INTEGER && size == 8 && H5Tget_sign(file_type) == H5T_SGN_2;
    case DType::kUint8: return cls == H5T_INTEGER && size == 1 && H5Tget_sign(file_type) == H5T_SGN_NONE;
  }
  return false;
}

std::string DescribeType(hid_t file_type) {
  const H5T_class_t cls = H5Tget_class(file_type);
  const size_t size = H5Tget_size(file_type);
  if (cls == H5T_FLOAT) return "float" + std::to_string(8 * size);
  if (cls == H5T_INTEGER) {
    return (H5Tget_sign(file_type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(8 * size);
  }
  if (cls == H5T_STRING) return "string";
  return "HDF5 type class " + std::to_string(static_cast<int>(cls));
}

Shape SpaceShape(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank <= 0) return {};
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  return Shape(dims.begin(), dims.end());
}

// Variable-length UTF-8: what older files hold, read for them.
Handle StringType() {
  Handle t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

// What we write: fixed-length, null-padded UTF-8 of `size` bytes. Its bytes live in the
// attribute's (checksummed) object header; variable-length strings live in HDF5's global heap,
// which has no checksum, and HDF5 1.10 overruns memory on a damaged heap reference.
Handle FixedStringType(size_t size) {
  Handle t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), std::max<size_t>(size, 1));
  H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

}  // namespace

std::string ToString(DType type) {
  switch (type) {
    case DType::kFloat32: return "float32";
    case DType::kFloat64: return "float64";
    case DType::kInt64: return "int64";
    case DType::kUint8: return "uint8";
  }
  return "?";
}

std::string ToString(const Shape& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

int64_t H5File::Count(const Shape& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

// Throws H5Error "<what> '<inner path>' in <file>: <hdf5 message>".
#define BSAC_H5_FAIL(what, inner)                                                         \
  do {                                                                                    \
    const std::string hdf5_message = TakeHdf5Error();                                     \
    throw H5Error(std::string(what) + " '" + ForHdf5(inner) + "' in " + path_ +           \
                  (hdf5_message.empty() ? std::string() : ": " + hdf5_message));          \
  } while (0)

H5File H5File::Create(const std::string& path) {
  SilenceHdf5();
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // HDF5 1.8 object formats: checksummed superblock and object headers, readable by 1.8+.
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_obj_track_times(fcpl.get(), 0);  // the root group: no timestamps either
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
  if (id < 0) {
    throw H5Error("cannot create HDF5 file " + path + ": " + TakeHdf5Error() +
                  " (does the folder exist and is it writable?)");
  }
  return H5File(path, id);
}

H5File H5File::Open(const std::string& path, bool writable) {
  SilenceHdf5();
  if (access(path.c_str(), F_OK) != 0) throw H5Error("no such file: " + path);
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw H5Error(path + " is not an HDF5 file (no HDF5 signature; truncated or another format)");
  }
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  const hid_t id = H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl.get());
  if (id < 0) {
    throw H5Error("cannot open HDF5 file " + path + ": " + TakeHdf5Error() +
                  " (the file is damaged or truncated)");
  }
  return H5File(path, id);
}

H5File::H5File(H5File&& other) noexcept : path_(std::move(other.path_)), id_(other.id_) {
  other.id_ = -1;
}

H5File& H5File::operator=(H5File&& other) noexcept {
  std::swap(path_, other.path_);
  std::swap(id_, other.id_);
  return *this;
}

H5File::~H5File() {
  if (id_ >= 0) {
    H5Fclose(id_);
    H5Eclear2(H5E_DEFAULT);
  }
}

void H5File::Close() {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = -1;
  if (H5Fclose(id) < 0) {
    throw H5Error("cannot finish writing " + path_ + ": " + TakeHdf5Error());
  }
}

void H5File::Flush() {
  if (H5Fflush(id_, H5F_SCOPE_GLOBAL) < 0) BSAC_H5_FAIL("cannot flush", "/");
}

void H5File::CheckCount(const std::string& path, int64_t count, const Shape& shape) const {
  if (count != Count(shape)) {
    throw H5Error("dataset '" + ForHdf5(path) + "' in " + path_ + ": " + std::to_string(count) +
                  " elements for shape " + ToString(shape));
  }
}

bool H5File::Exists(const std::string& path) const {
  const std::string p = Normalize(path);
  if (p.empty()) return true;
  // H5Lexists fails rather than returning false when an intermediate group is missing.
  size_t pos = 0;
  while (true) {
    pos = p.find('/', pos + 1);
    std::string prefix(1, '/');
    prefix.append(p, 0, pos);
    const htri_t e = H5Lexists(id_, prefix.c_str(), H5P_DEFAULT);
    if (e <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    if (pos == std::string::npos) return true;
  }
}

bool H5File::IsDataset(const std::string& path) const {
  if (!Exists(path)) return false;
  Handle obj(H5Oopen(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  if (!obj.ok()) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  return H5Iget_type(obj.get()) == H5I_DATASET;
}

void H5File::CreateGroup(const std::string& path) {
  const std::string p = Normalize(path);
  if (p.empty() || Exists(p)) return;
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Handle gcpl(H5Pcreate(H5P_GROUP_CREATE));
  H5Pset_obj_track_times(gcpl.get(), 0);
  Handle g(H5Gcreate2(id_, ForHdf5(p).c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT));
  if (!g.ok()) BSAC_H5_FAIL("cannot create group", p);
}

namespace {

struct VisitData {
  std::vector<std::string>* out;
  std::string prefix;
};

herr_t VisitLink(hid_t group, const char* name, const H5L_info_t* /*info*/, void* data) {
  auto* v = static_cast<VisitData*>(data);
  Handle obj(H5Oopen(group, name, H5P_DEFAULT));
  if (obj.ok() && H5Iget_type(obj.get()) == H5I_DATASET) v->out->push_back(v->prefix + name);
  H5Eclear2(H5E_DEFAULT);
  return 0;
}

herr_t ListLink(hid_t /*group*/, const char* name, const H5L_info_t* /*info*/, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

}  // namespace

std::vector<std::string> H5File::ListDatasets(const std::string& group) const {
  std::vector<std::string> out;
  const std::string g = Normalize(group);
  Handle obj(H5Oopen(id_, ForHdf5(g).c_str(), H5P_DEFAULT));
  if (!obj.ok()) BSAC_H5_FAIL("no group", g);
  VisitData data{&out, g.empty() ? "" : g + "/"};
  if (H5Lvisit(obj.get(), H5_INDEX_NAME, H5_ITER_INC, VisitLink, &data) < 0) {
    BSAC_H5_FAIL("cannot list the datasets of", g);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> H5File::ListChildren(const std::string& group) const {
  std::vector<std::string> out;
  const std::string g = Normalize(group);
  Handle obj(H5Oopen(id_, ForHdf5(g).c_str(), H5P_DEFAULT));
  if (!obj.ok() || H5Iget_type(obj.get()) != H5I_GROUP) BSAC_H5_FAIL("no group", g);
  if (H5Literate(obj.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, ListLink, &out) < 0) {
    BSAC_H5_FAIL("cannot list", g);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void H5File::Remove(const std::string& path) {
  if (H5Ldelete(id_, ForHdf5(path).c_str(), H5P_DEFAULT) < 0) BSAC_H5_FAIL("cannot remove", path);
}

void H5File::CreateDataset(const std::string& path, DType type, const Shape& shape,
                           const DatasetOptions& options) {
  const std::string p = Normalize(path);
  if (p.empty()) throw H5Error("a dataset needs a name (file " + path_ + ")");
  for (int64_t d : shape) {
    if (d < 0) throw H5Error("dataset '" + ForHdf5(p) + "': negative shape " + ToString(shape));
  }
  if (Exists(p)) BSAC_H5_FAIL("dataset already exists:", p);
  const size_t slash = p.rfind('/');
  if (slash != std::string::npos) CreateGroup(p.substr(0, slash));

  const int rank = static_cast<int>(shape.size());
  std::vector<hsize_t> dims(shape.begin(), shape.end()), max_dims = dims;
  if (options.extendable && rank > 0) max_dims[0] = H5S_UNLIMITED;
  Handle space(rank == 0 ? H5Screate(H5S_SCALAR)
                         : H5Screate_simple(rank, dims.data(), max_dims.data()));
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(dcpl.get(), 0);
  const int64_t count = Count(shape);
  const int64_t bytes = count * static_cast<int64_t>(ElementSize(type));
  const int64_t row_elems = rank > 0 && shape[0] > 0 ? count / shape[0] : 0;
  int64_t chunk_rows = options.chunk_rows;
  if (options.extendable && chunk_rows <= 0) chunk_rows = 1024;
  if (chunk_rows <= 0 && options.checksum && rank > 0 && count > 0 && bytes > 16384) {
    // Checksummed by chunk: whole up to 1 MiB, else about 1 MiB chunks.
    const int64_t row_bytes = row_elems * static_cast<int64_t>(ElementSize(type));
    chunk_rows = std::max<int64_t>(1, std::min<int64_t>(shape[0], (1 << 20) / row_bytes));
  }
  const bool any_zero = std::any_of(shape.begin() + (rank > 0 ? 1 : 0), shape.end(),
                                    [](int64_t d) { return d == 0; });
  if (chunk_rows > 0 && rank > 0 && !any_zero && (shape[0] > 0 || options.extendable)) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = static_cast<hsize_t>(options.extendable ? chunk_rows
                                                       : std::min(chunk_rows, shape[0]));
    H5Pset_chunk(dcpl.get(), rank, chunk.data());
    if (options.checksum) H5Pset_fletcher32(dcpl.get());
    if (options.deflate > 0) {
      H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(std::min(options.deflate, 9)));
    }
  } else if (count > 0 && bytes <= 16384) {
    // Small data lives in the (checksummed) object header.
    H5Pset_layout(dcpl.get(), H5D_COMPACT);
  } else if (options.extendable) {
    throw H5Error("dataset '" + ForHdf5(p) + "': an extendable dataset needs a rank >= 1");
  }
  Handle ds(H5Dcreate2(id_, ForHdf5(p).c_str(), FileType(type), space.get(), H5P_DEFAULT,
                       dcpl.get(), H5P_DEFAULT));
  if (!ds.ok()) BSAC_H5_FAIL("cannot create dataset", p);
}

void H5File::Write(const std::string& path, DType type, const void* data, const Shape& shape,
                   const DatasetOptions& options) {
  CreateDataset(path, type, shape, options);
  if (Count(shape) == 0) return;
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  if (!ds.ok() || H5Dwrite(ds.get(), MemType(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    BSAC_H5_FAIL("cannot write dataset", path);
  }
}

Shape H5File::DatasetShape(const std::string& path) const {
  if (!IsDataset(path)) BSAC_H5_FAIL("missing dataset", path);
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  Handle space(H5Dget_space(ds.get()));
  if (!space.ok()) BSAC_H5_FAIL("cannot read the shape of", path);
  return SpaceShape(space.get());
}

DType H5File::DatasetType(const std::string& path) const {
  if (!IsDataset(path)) BSAC_H5_FAIL("missing dataset", path);
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  Handle type(H5Dget_type(ds.get()));
  for (DType t : {DType::kFloat32, DType::kFloat64, DType::kInt64, DType::kUint8}) {
    if (SameKind(type.get(), t)) return t;
  }
  throw H5Error("dataset '" + ForHdf5(path) + "' in " + path_ + " has type " +
                DescribeType(type.get()) + ", which this program does not read");
}

namespace {

// HDF5 allocates what a chunk's index entry says the chunk stores before reading it, so one
// damaged size field asks for gigabytes (found by fuzz_rollout). No dataset stores more bytes
// than its file holds. Returns the stored bytes.
double CheckStoredSize(hid_t file, hid_t ds, const std::string& file_path,
                       const std::string& path) {
  hsize_t file_size = 0;
  const hsize_t stored = H5Dget_storage_size(ds);
  if (H5Fget_filesize(file, &file_size) >= 0 && stored > file_size) {
    throw H5Error("dataset '" + ForHdf5(path) + "' in " + file_path + " claims to store " +
                  std::to_string(stored) + " bytes in a file of " + std::to_string(file_size) +
                  " (a damaged chunk index; the file is not usable)");
  }
  return static_cast<double>(stored);
}

}  // namespace

void H5File::CheckReadable(const std::string& path, DType type, const Shape& expected) const {
  if (!IsDataset(path)) BSAC_H5_FAIL("missing dataset", path);
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  Handle space(H5Dget_space(ds.get()));
  Handle file_type(H5Dget_type(ds.get()));
  if (!ds.ok() || !space.ok() || !file_type.ok()) BSAC_H5_FAIL("cannot open dataset", path);
  const Shape shape = SpaceShape(space.get());
  if (shape != expected) {
    throw H5Error("dataset '" + ForHdf5(path) + "' in " + path_ + " has shape " +
                  ToString(shape) + ", expected " + ToString(expected));
  }
  if (!SameKind(file_type.get(), type)) {
    throw H5Error("dataset '" + ForHdf5(path) + "' in " + path_ + " has type " +
                  DescribeType(file_type.get()) + ", expected " + ToString(type));
  }
  const double bytes = static_cast<double>(Count(shape)) * static_cast<double>(ElementSize(type));
  const double stored = CheckStoredSize(id_, ds.get(), path_, path);
  constexpr double kMaxRatio = 1100, kSmall = 1 << 20;  // deflate expands at most 1032x
  if (bytes > kSmall && bytes > kMaxRatio * stored) {
    throw H5Error("dataset '" + ForHdf5(path) + "' in " + path_ + " claims " +
                  std::to_string(static_cast<int64_t>(bytes)) + " bytes but stores " +
                  std::to_string(static_cast<int64_t>(stored)) +
                  " (a damaged or forged size; the file is not usable)");
  }
}

void H5File::Read(const std::string& path, DType type, void* out, const Shape& expected) const {
  CheckReadable(path, type, expected);
  if (Count(expected) == 0) return;
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  if (!ds.ok()) BSAC_H5_FAIL("cannot open dataset", path);
  if (H5Dread(ds.get(), MemType(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    BSAC_H5_FAIL("cannot read dataset (damaged data?)", path);
  }
}

namespace {

// Selects rows [first, first + rows) of a dataset's space; returns the memory space.
Handle SelectRows(hid_t space, int64_t first, int64_t rows) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(std::max(rank, 1));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  std::vector<hsize_t> start(rank, 0), count = dims;
  start[0] = static_cast<hsize_t>(first);
  count[0] = static_cast<hsize_t>(rows);
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  return Handle(H5Screate_simple(rank, count.data(), nullptr));
}

}  // namespace

void H5File::WriteRows(const std::string& path, DType type, const void* data, int64_t first_row,
                       int64_t rows) {
  if (rows <= 0) return;
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  if (!ds.ok()) BSAC_H5_FAIL("missing dataset", path);
  Handle space(H5Dget_space(ds.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1) BSAC_H5_FAIL("row writes need a dataset of rank >= 1:", path);
  std::vector<hsize_t> dims(rank), max_dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), max_dims.data());
  if (first_row < 0) BSAC_H5_FAIL("negative row in a write to", path);
  const hsize_t end = static_cast<hsize_t>(first_row + rows);
  if (end > dims[0]) {
    if (max_dims[0] != H5S_UNLIMITED) {
      throw H5Error("rows [" + std::to_string(first_row) + ", " + std::to_string(end) +
                    ") are outside dataset '" + ForHdf5(path) + "' of " +
                    std::to_string(dims[0]) + " rows in " + path_);
    }
    dims[0] = end;
    if (H5Dset_extent(ds.get(), dims.data()) < 0) BSAC_H5_FAIL("cannot extend", path);
    space = Handle(H5Dget_space(ds.get()));
  }
  Handle mem = SelectRows(space.get(), first_row, rows);
  if (H5Dwrite(ds.get(), MemType(type), mem.get(), space.get(), H5P_DEFAULT, data) < 0) {
    BSAC_H5_FAIL("cannot write rows of", path);
  }
}

void H5File::ReadRows(const std::string& path, DType type, void* out, int64_t first_row,
                      int64_t rows) const {
  if (rows <= 0) return;
  if (!IsDataset(path)) BSAC_H5_FAIL("missing dataset", path);
  Handle ds(H5Dopen2(id_, ForHdf5(path).c_str(), H5P_DEFAULT));
  Handle space(H5Dget_space(ds.get()));
  Handle file_type(H5Dget_type(ds.get()));
  if (!SameKind(file_type.get(), type)) {
    throw H5Error("dataset '" + ForHdf5(path) + "' in " + path_ + " has type " +
                  DescribeType(file_type.get()) + ", expected " + ToString(type));
  }
  const Shape shape = SpaceShape(space.get());
  if (shape.empty() || first_row < 0 || first_row + rows > shape[0]) {
    throw H5Error("rows [" + std::to_string(first_row) + ", " + std::to_string(first_row + rows) +
                  ") are outside dataset '" + ForHdf5(path) + "' of shape " + ToString(shape) +
                  " in " + path_);
  }
  CheckStoredSize(id_, ds.get(), path_, path);
  Handle mem = SelectRows(space.get(), first_row, rows);
  if (H5Dread(ds.get(), MemType(type), mem.get(), space.get(), H5P_DEFAULT, out) < 0) {
    BSAC_H5_FAIL("cannot read rows of (damaged data?)", path);
  }
}

// ---- attributes ----

namespace {

// Opens the object `path` (root, group or dataset) of file `file`.
Handle OpenObject(hid_t file, const std::string& path) {
  return Handle(H5Oopen(file, ForHdf5(path).c_str(), H5P_DEFAULT));
}

}  // namespace

#define BSAC_H5_ATTR_FAIL(what, object, name)                                               \
  do {                                                                                      \
    const std::string hdf5_message = TakeHdf5Error();                                       \
    throw H5Error(std::string(what) + " '" + (name) + "' of '" + ForHdf5(object) + "' in " + \
                  path_ + (hdf5_message.empty() ? std::string() : ": " + hdf5_message));    \
  } while (0)

namespace {

// Creates (replacing) attribute `name` of `obj` with `type` and `space`, writes `data`.
bool WriteAttribute(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                    hid_t space, const void* data) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle attr(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT));
  return attr.ok() && H5Awrite(attr.get(), mem_type, data) >= 0;
}

}  // namespace

void H5File::SetString(const std::string& object, const std::string& name,
                       const std::string& value) {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) BSAC_H5_ATTR_FAIL("no object for attribute", object, name);
  Handle type = FixedStringType(value.size());
  Handle space(H5Screate(H5S_SCALAR));
  std::string text = value;
  text.resize(std::max<size_t>(value.size(), 1), '\0');
  if (!WriteAttribute(obj.get(), name, type.get(), type.get(), space.get(), text.data())) {
    BSAC_H5_ATTR_FAIL("cannot write attribute", object, name);
  }
}

void H5File::SetInt(const std::string& object, const std::string& name, int64_t value) {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) BSAC_H5_ATTR_FAIL("no object for attribute", object, name);
  Handle space(H5Screate(H5S_SCALAR));
  if (!WriteAttribute(obj.get(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, space.get(), &value)) {
    BSAC_H5_ATTR_FAIL("cannot write attribute", object, name);
  }
}

void H5File::SetDouble(const std::string& object, const std::string& name, double value) {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) BSAC_H5_ATTR_FAIL("no object for attribute", object, name);
  Handle space(H5Screate(H5S_SCALAR));
  if (!WriteAttribute(obj.get(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), &value)) {
    BSAC_H5_ATTR_FAIL("cannot write attribute", object, name);
  }
}

void H5File::SetStrings(const std::string& object, const std::string& name,
                        const std::vector<std::string>& values) {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) BSAC_H5_ATTR_FAIL("no object for attribute", object, name);
  size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size());
  Handle type = FixedStringType(width);
  const hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  std::vector<char> texts(width * std::max<size_t>(values.size(), 1), '\0');
  for (size_t i = 0; i < values.size(); ++i) {
    std::copy(values[i].begin(), values[i].end(), texts.begin() + i * width);
  }
  if (!WriteAttribute(obj.get(), name, type.get(), type.get(), space.get(), texts.data())) {
    BSAC_H5_ATTR_FAIL("cannot write attribute", object, name);
  }
}

void H5File::SetInts(const std::string& object, const std::string& name,
                     const std::vector<int64_t>& values) {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) BSAC_H5_ATTR_FAIL("no object for attribute", object, name);
  const hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  const int64_t none = 0;
  if (!WriteAttribute(obj.get(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, space.get(),
                      values.empty() ? &none : values.data())) {
    BSAC_H5_ATTR_FAIL("cannot write attribute", object, name);
  }
}

bool H5File::HasAttribute(const std::string& object, const std::string& name) const {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  const htri_t e = H5Aexists(obj.get(), name.c_str());
  H5Eclear2(H5E_DEFAULT);
  return e > 0;
}

namespace {

herr_t CollectAttribute(hid_t /*obj*/, const char* name, const H5A_info_t* /*info*/, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

}  // namespace

std::vector<std::string> H5File::ListAttributes(const std::string& object) const {
  Handle obj = OpenObject(id_, object);
  if (!obj.ok()) BSAC_H5_FAIL("no object", object);
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Aiterate2(obj.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, CollectAttribute, &names) < 0) {
    BSAC_H5_FAIL("cannot list the attributes of", object);
  }
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

// An open attribute with its type and element count.
struct OpenAttr {
  Handle attr, type, space;
  int64_t count = 0;
  bool scalar = false;
};

}  // namespace

// Opens attribute `name`, checks its class; count < 0 accepts any element count.
#define BSAC_OPEN_ATTR(a, object, name, cls, what)                                          \
  OpenAttr a;                                                                               \
  {                                                                                         \
    Handle obj = OpenObject(id_, object);                                                   \
    if (!obj.ok()) BSAC_H5_ATTR_FAIL("no object for attribute", object, name);              \
    if (H5Aexists(obj.get(), (name).c_str()) <= 0) {                                        \
      BSAC_H5_ATTR_FAIL("missing attribute", object, name);                                 \
    }                                                                                       \
    a.attr = Handle(H5Aopen(obj.get(), (name).c_str(), H5P_DEFAULT));                       \
    a.type = Handle(H5Aget_type(a.attr.get()));                                             \
    a.space = Handle(H5Aget_space(a.attr.get()));                                           \
    if (!a.attr.ok() || !a.type.ok() || !a.space.ok()) {                                    \
      BSAC_H5_ATTR_FAIL("cannot open attribute", object, name);                             \
    }                                                                                       \
    if (H5Tget_class(a.type.get()) != (cls)) {                                              \
      throw H5Error("attribute '" + (name) + "' of '" + ForHdf5(object) + "' in " + path_ + \
                    " is a " + DescribeType(a.type.get()) + ", expected " + (what));        \
    }                                                                                       \
    a.scalar = H5Sget_simple_extent_type(a.space.get()) == H5S_SCALAR;                      \
    a.count = H5Sget_simple_extent_npoints(a.space.get());                                  \
  }

namespace {

std::vector<std::string> ReadStrings(const OpenAttr& a, bool* ok) {
  std::vector<std::string> out;
  *ok = false;
  if (H5Tis_variable_str(a.type.get()) > 0) {
    std::vector<char*> texts(static_cast<size_t>(a.count), nullptr);
    Handle mem = StringType();
    if (a.count > 0 && H5Aread(a.attr.get(), mem.get(), texts.data()) < 0) return out;
    for (char* t : texts) out.emplace_back(t != nullptr ? t : "");
    if (a.count > 0) H5Dvlen_reclaim(mem.get(), a.space.get(), H5P_DEFAULT, texts.data());
  } else {
    const size_t size = H5Tget_size(a.type.get());
    std::vector<char> buf(size * static_cast<size_t>(a.count) + 1, '\0');
    Handle mem(H5Tcopy(a.type.get()));
    if (a.count > 0 && H5Aread(a.attr.get(), mem.get(), buf.data()) < 0) return out;
    for (int64_t i = 0; i < a.count; ++i) {
      const char* s = buf.data() + i * size;
      out.emplace_back(s, strnlen(s, size));
    }
  }
  *ok = true;
  return out;
}

}  // namespace

std::string H5File::GetString(const std::string& object, const std::string& name) const {
  BSAC_OPEN_ATTR(a, object, name, H5T_STRING, "a string");
  if (!a.scalar || a.count != 1) {
    throw H5Error("attribute '" + name + "' of '" + ForHdf5(object) + "' in " + path_ +
                  " is an array of " + std::to_string(a.count) + ", expected one string");
  }
  bool ok = false;
  std::vector<std::string> v = ReadStrings(a, &ok);
  if (!ok || v.size() != 1) BSAC_H5_ATTR_FAIL("cannot read attribute", object, name);
  return v[0];
}

std::vector<std::string> H5File::GetStrings(const std::string& object,
                                            const std::string& name) const {
  BSAC_OPEN_ATTR(a, object, name, H5T_STRING, "a string array");
  bool ok = false;
  std::vector<std::string> v = ReadStrings(a, &ok);
  if (!ok) BSAC_H5_ATTR_FAIL("cannot read attribute", object, name);
  return v;
}

int64_t H5File::GetInt(const std::string& object, const std::string& name) const {
  BSAC_OPEN_ATTR(a, object, name, H5T_INTEGER, "an integer");
  if (a.count != 1) {
    throw H5Error("attribute '" + name + "' of '" + ForHdf5(object) + "' in " + path_ +
                  " holds " + std::to_string(a.count) + " values, expected one integer");
  }
  int64_t v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_INT64, &v) < 0) {
    BSAC_H5_ATTR_FAIL("cannot read attribute", object, name);
  }
  return v;
}

std::vector<int64_t> H5File::GetInts(const std::string& object, const std::string& name) const {
  BSAC_OPEN_ATTR(a, object, name, H5T_INTEGER, "an integer array");
  std::vector<int64_t> v(static_cast<size_t>(a.count));
  if (a.count > 0 && H5Aread(a.attr.get(), H5T_NATIVE_INT64, v.data()) < 0) {
    BSAC_H5_ATTR_FAIL("cannot read attribute", object, name);
  }
  return v;
}

double H5File::GetDouble(const std::string& object, const std::string& name) const {
  BSAC_OPEN_ATTR(a, object, name, H5T_FLOAT, "a float");
  if (a.count != 1) {
    throw H5Error("attribute '" + name + "' of '" + ForHdf5(object) + "' in " + path_ +
                  " holds " + std::to_string(a.count) + " values, expected one float");
  }
  double v = 0;
  if (H5Aread(a.attr.get(), H5T_NATIVE_DOUBLE, &v) < 0) {
    BSAC_H5_ATTR_FAIL("cannot read attribute", object, name);
  }
  return v;
}

// ---- atomic writes ----

namespace {

std::pair<std::string, std::string> SplitPath(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return {".", path};
  return {slash == 0 ? "/" : path.substr(0, slash), path.substr(slash + 1)};
}

void FsyncPath(const std::string& path, bool directory) {
  const int fd = open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw H5Error("cannot open " + path + " to sync it: " + std::strerror(errno));
  const int rc = fsync(fd);
  const int err = errno;
  close(fd);
  // Some file systems refuse fsync on folders; the rename itself is still atomic there.
  if (rc != 0 && !(directory && (err == EINVAL || err == EBADF))) {
    throw H5Error("cannot sync " + path + ": " + std::strerror(err));
  }
}

}  // namespace

std::string TemporaryPath(const std::string& path) {
  const auto [dir, name] = SplitPath(path);
  return (dir == "." && path.find('/') == std::string::npos ? "" : dir + "/") + "." + name +
         ".tmp-" + std::to_string(getpid());
}

void CommitRename(const std::string& from, const std::string& to) {
  FsyncPath(from, false);
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    std::remove(from.c_str());
    throw H5Error("cannot rename " + from + " to " + to + ": " + err);
  }
  FsyncPath(SplitPath(to).first, true);
}

void AtomicWrite(const std::string& path, const std::function<void(H5File&)>& write) {
  const std::string tmp = TemporaryPath(path);
  try {
    H5File file = H5File::Create(tmp);
    write(file);
    file.Flush();
    file.Close();
    CommitRename(tmp, path);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
}

void AtomicWriteText(const std::string& path, const std::string& text) {
  const std::string tmp = TemporaryPath(path);
  {
    std::ofstream out(tmp, std::ios::trunc | std::ios::binary);
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw H5Error("cannot write " + tmp);
    }
  }
  try {
    CommitRename(tmp, path);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
}

int RemoveStaleTemporaries(const std::string& folder) {
  DIR* dir = opendir(folder.c_str());
  if (dir == nullptr) return 0;
  int removed = 0;
  while (const dirent* entry = readdir(dir)) {
    const std::string name = entry->d_name;
    const size_t tag = name.rfind(".tmp-");
    if (name.empty() || name[0] != '.' || tag == std::string::npos) continue;
    const std::string pid_text = name.substr(tag + 5);
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
    if (pid != getpid() && kill(pid, 0) != 0 && errno == ESRCH) {
      removed += std::remove((folder + "/" + name).c_str()) == 0;
    }
  }
  closedir(dir);
  return removed;
}

}  // namespace bsac::io
