#include "core/hdf5_io.h"

#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <map>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5_read_driver.h"
#include "core/progress.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

constexpr const char* kUnits = "metres";
constexpr const char* kPixelConvention = "opencv: centre of top-left pixel is (0,0)";
constexpr const char* kCameraConvention =
    "opencv: x right, y down, z forward; cam_from_world maps world to camera";

// Aim for about 1 MiB per chunk of the track arrays: big enough for gzip, small enough that
// h5py slices of a few tracks stay cheap.
constexpr size_t kTrackChunkBytes = 1 << 20;

// Holds the process-wide HDF5 lock and turns off HDF5's automatic error printing for this
// thread (the error stack is per thread in thread-safe builds); failures become exceptions.
class Hdf5Lock {
 public:
  Hdf5Lock() : lock_(Hdf5Mutex()) {
    thread_local bool silenced = false;
    if (!silenced) {
      H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
      silenced = true;
    }
  }

  // Runs `f` without the lock, for caller code (a FrameSource) that may use HDF5 from other
  // threads, which would deadlock if this thread kept the lock meanwhile. The lock is held again
  // when `f` returns or throws, so HDF5 handles are never closed unlocked.
  template <typename F>
  auto Unlocked(F&& f) {
    lock_.unlock();
    try {
      auto result = f();
      lock_.lock();
      return result;
    } catch (...) {
      lock_.lock();
      throw;
    }
  }

 private:
  std::unique_lock<std::recursive_mutex> lock_;
};

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      Reset();
      id_ = std::exchange(other.id_, -1);
      close_ = other.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Reset(); }

  bool Valid() const { return id_ >= 0; }
  hid_t Id() const { return id_; }
  void Reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = -1;
  }
  // Closes now and reports whether HDF5 accepted (a file's close flushes its data).
  bool Close() {
    const bool ok = id_ < 0 || close_ == nullptr || close_(id_) >= 0;
    id_ = -1;
    return ok;
  }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

template <typename T>
hid_t NativeType();
template <>
hid_t NativeType<uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <>
hid_t NativeType<int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
hid_t NativeType<float>() {
  return H5T_NATIVE_FLOAT;
}
template <>
hid_t NativeType<double>() {
  return H5T_NATIVE_DOUBLE;
}

// The file-format type a native type is stored as (little-endian, as numpy defaults to).
template <typename T>
hid_t FileType();
template <>
hid_t FileType<uint8_t>() {
  return H5T_STD_U8LE;
}
template <>
hid_t FileType<int32_t>() {
  return H5T_STD_I32LE;
}
template <>
hid_t FileType<float>() {
  return H5T_IEEE_F32LE;
}
template <>
hid_t FileType<double>() {
  return H5T_IEEE_F64LE;
}

template <typename T>
const char* TypeName();
template <>
const char* TypeName<uint8_t>() {
  return "uint8";
}
template <>
const char* TypeName<int32_t>() {
  return "int32";
}
template <>
const char* TypeName<float>() {
  return "float32";
}
template <>
const char* TypeName<double>() {
  return "float64";
}

std::string ShapeText(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (size_t i = 0; i < dims.size(); ++i) {
    s += (i ? ", " : "") + std::to_string(dims[i]);
  }
  if (dims.size() == 1) s += ",";
  return s + ")";
}

// ---------------------------------------------------------------------------------------------
// Writing

class Writer {
 public:
  Writer(const fs::path& target, const fs::path& temp) : file_(target.string()) {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // The oldest format that has everything we use, so older h5py/HDF5 builds read our files.
    if (fapl.Valid()) H5Pset_libver_bounds(fapl.Id(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18);
    // No modification times in object headers (here the root group's; CreateGroup and
    // CreateDataset do the same): the same content gives the same bytes on every run.
    Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
    if (fcpl.Valid()) H5Pset_obj_track_times(fcpl.Id(), 0);
    root_ = Handle(H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, fcpl.Valid() ? fcpl.Id() : H5P_DEFAULT, fapl.Id()),
                   H5Fclose);
    if (!root_.Valid()) throw IoError(fmt::format("{}: cannot create the HDF5 file", file_));
  }

  hid_t Root() const { return root_.Id(); }

  void Check(herr_t status, const std::string& what) const {
    if (status < 0) throw IoError(fmt::format("{}: cannot write {}", file_, what));
  }
  Handle Checked(hid_t id, Handle::Closer close, const std::string& what) const {
    if (id < 0) throw IoError(fmt::format("{}: cannot write {}", file_, what));
    return Handle(id, close);
  }

  Handle CreateGroup(hid_t parent, const std::string& name) const {
    Handle gcpl = Checked(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, name);
    Check(H5Pset_obj_track_times(gcpl.Id(), 0), name);
    return Checked(
        H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.Id(), H5P_DEFAULT), H5Gclose, name);
  }

  void StringAttr(hid_t loc, const std::string& name, const std::string& value) const {
    // Variable-length UTF-8, which h5py returns as str.
    Handle type = Checked(H5Tcopy(H5T_C_S1), H5Tclose, name);
    Check(H5Tset_size(type.Id(), H5T_VARIABLE), name);
    Check(H5Tset_cset(type.Id(), H5T_CSET_UTF8), name);
    Handle space = Checked(H5Screate(H5S_SCALAR), H5Sclose, name);
    Handle attr =
        Checked(H5Acreate2(loc, name.c_str(), type.Id(), space.Id(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose,
                "attribute " + name);
    const char* data = value.c_str();
    Check(H5Awrite(attr.Id(), type.Id(), &data), "attribute " + name);
  }

  void IntAttr(hid_t loc, const std::string& name, int32_t value) const {
    Handle space = Checked(H5Screate(H5S_SCALAR), H5Sclose, name);
    Handle attr =
        Checked(H5Acreate2(loc, name.c_str(), H5T_STD_I32LE, space.Id(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose,
                "attribute " + name);
    Check(H5Awrite(attr.Id(), H5T_NATIVE_INT32, &value), "attribute " + name);
  }

  // Creates a dataset. `chunk` empty = contiguous; compression applies to chunked datasets only
  // (HDF5 filters need chunks, and zero-sized datasets cannot be chunked).
  template <typename T>
  Handle CreateDataset(hid_t loc,
                       const std::string& name,
                       const std::vector<hsize_t>& dims,
                       std::vector<hsize_t> chunk,
                       int gzip_level) const {
    for (hsize_t d : dims) {
      if (d == 0) chunk.clear();
    }
    Handle space = Checked(
        H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, name);
    Handle dcpl = Checked(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, name);
    Check(H5Pset_obj_track_times(dcpl.Id(), 0), name);
    if (!chunk.empty()) {
      Check(H5Pset_chunk(dcpl.Id(), static_cast<int>(chunk.size()), chunk.data()), name);
      if (gzip_level > 0) {
        Check(H5Pset_shuffle(dcpl.Id()), name);
        Check(H5Pset_deflate(dcpl.Id(), static_cast<unsigned>(gzip_level)), name);
      }
    }
    return Checked(
        H5Dcreate2(
            loc, name.c_str(), FileType<T>(), space.Id(), H5P_DEFAULT, dcpl.Id(), H5P_DEFAULT),
        H5Dclose,
        name);
  }

  // Writes a whole array: contiguous when uncompressed, else chunked by rows of the first
  // dimension to about kTrackChunkBytes.
  template <typename T>
  void Array(hid_t loc,
             const std::string& name,
             const std::vector<hsize_t>& dims,
             const T* data,
             int gzip_level) const {
    size_t row_bytes = sizeof(T);
    for (size_t i = 1; i < dims.size(); ++i) row_bytes *= dims[i];
    std::vector<hsize_t> chunk;
    if (gzip_level > 0) {
      chunk = dims;
      chunk[0] = std::max<hsize_t>(
          1, std::min<hsize_t>(dims[0], kTrackChunkBytes / std::max<size_t>(row_bytes, 1)));
    }
    Handle ds = CreateDataset<T>(loc, name, dims, chunk, gzip_level);
    hsize_t count = 1;
    for (hsize_t d : dims) count *= d;
    if (count > 0)
      Check(H5Dwrite(ds.Id(), NativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  }

  // Writes element [t] of the first dimension of `ds` (one frame) from `data`.
  void Frame(hid_t ds, const std::string& name, int t, hid_t mem_type, const void* data) const {
    Handle file_space = Checked(H5Dget_space(ds), H5Sclose, name);
    const int rank = H5Sget_simple_extent_ndims(file_space.Id());
    std::vector<hsize_t> dims(rank);
    H5Sget_simple_extent_dims(file_space.Id(), dims.data(), nullptr);
    std::vector<hsize_t> start(rank, 0), count = dims;
    start[0] = static_cast<hsize_t>(t);
    count[0] = 1;
    Check(H5Sselect_hyperslab(
              file_space.Id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
          name);
    Handle mem_space = Checked(H5Screate_simple(rank, count.data(), nullptr), H5Sclose, name);
    Check(H5Dwrite(ds, mem_type, mem_space.Id(), file_space.Id(), H5P_DEFAULT, data),
          fmt::format("frame {} of {}", t, name));
  }

  void RootAttrs(const std::string& kind,
                 const std::string& source_format,
                 const std::string& name) const {
    IntAttr(Root(), "lt3d_schema_version", kHdf5SchemaVersion);
    StringAttr(Root(), "kind", kind);
    StringAttr(Root(), "source_format", source_format);
    StringAttr(Root(), "name", name);
    StringAttr(Root(), "units", kUnits);
    StringAttr(Root(), "pixel_convention", kPixelConvention);
    StringAttr(Root(), "camera_convention", kCameraConvention);
  }

  // Flushes and closes the file; HDF5 writes metadata on close, so a failure here is a failed
  // write.
  void Finish() {
    if (!root_.Close())
      throw IoError(fmt::format("{}: cannot finish writing the HDF5 file", file_));
  }

 private:
  std::string file_;
  Handle root_;
};

void WriteTrackGroup(const Writer& w,
                     const TrackSet& tracks,
                     QueryMode mode,
                     const std::vector<float>* occlusion_score,
                     int gzip_level) {
  Handle group = w.CreateGroup(w.Root(), "tracks");
  const hsize_t n = static_cast<hsize_t>(tracks.num_tracks),
                t = static_cast<hsize_t>(tracks.num_frames);
  w.StringAttr(group.Id(), "query_mode", QueryModeName(mode));
  w.Array(group.Id(), "xyz", {n, t, 3}, tracks.xyz.data(), gzip_level);
  w.Array(group.Id(), "uv", {n, t, 2}, tracks.uv.data(), gzip_level);
  w.Array(group.Id(), "occluded", {n, t}, tracks.occluded.data(), gzip_level);
  w.Array(group.Id(), "valid", {n, t}, tracks.valid.data(), gzip_level);
  w.Array(group.Id(), "query_frame", {n}, tracks.query_frame.data(), gzip_level);
  w.Array(group.Id(), "query_xyz", {n, 3}, tracks.query_xyz.data(), gzip_level);
  w.Array(group.Id(), "query_uv", {n, 2}, tracks.query_uv.data(), gzip_level);
  if (occlusion_score != nullptr && !occlusion_score->empty()) {
    w.Array(group.Id(), "occlusion_score", {n, t}, occlusion_score->data(), gzip_level);
  }
}

void CheckTracksForWrite(const std::string& file, const TrackSet& tracks, const char* what) {
  const std::string why = tracks.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "{}: cannot write {}: {}", file, what, why);
}

void CheckOptions(const std::string& file, const Hdf5WriteOptions& options) {
  const std::string why = options.Check();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "{}: {}", file, why);
}

// Makes `m` continuous (cv::Mat ROIs are not) so it can be handed to HDF5 as one block.
cv::Mat Continuous(const cv::Mat& m) { return m.isContinuous() ? m : m.clone(); }

// ---------------------------------------------------------------------------------------------
// Reading

class Reader {
 public:
  explicit Reader(const fs::path& path) : file_(path.string()) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: no such file", file_));
    if (fs::is_directory(path, ec))
      throw IoError(fmt::format("{}: is a folder, expected an HDF5 file", file_));
    const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
    if (is_hdf5 < 0) throw IoError(fmt::format("{}: cannot open for reading", file_));
    if (is_hdf5 == 0) throw FormatError(fmt::format("{}: not an HDF5 file", file_));
    root_ = std::make_shared<Handle>(OpenHdf5ForReading(path.string()), H5Fclose);
    if (!root_->Valid()) {
      throw FormatError(fmt::format("{}: damaged or truncated HDF5 file (cannot open it)", file_));
    }
  }

  const std::string& File() const { return file_; }
  hid_t Root() const { return root_->Id(); }
  std::shared_ptr<Handle> SharedRoot() const { return root_; }

  [[noreturn]] void Fail(const std::string& what) const {
    throw FormatError(fmt::format("{}: {}", file_, what));
  }

  // True when every component of `path` (relative to `loc`) exists.
  bool Exists(hid_t loc, const std::string& path) const {
    std::string prefix = !path.empty() && path[0] == '/' ? "/" : "";
    size_t pos = 0;
    while (pos <= path.size()) {
      size_t end = path.find('/', pos);
      if (end == std::string::npos) end = path.size();
      if (end > pos) {
        prefix += (prefix.empty() || prefix.back() == '/' ? "" : "/") + path.substr(pos, end - pos);
        if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      }
      pos = end + 1;
    }
    return H5Oexists_by_name(loc, path.c_str(), H5P_DEFAULT) > 0;
  }

  Handle OpenGroup(hid_t loc, const std::string& path) const {
    if (!Exists(loc, path)) Fail(fmt::format("required group {} is missing", path));
    Handle g(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.Valid()) Fail(fmt::format("{} is not a group", path));
    return g;
  }

  // Opens a dataset and checks its rank, shape and that it holds numbers. `pattern` gives each
  // dimension as a number or a name; a name binds to the first size seen (in `sizes`) and must
  // match wherever it appears again. Returns an invalid handle when the dataset is absent and
  // not `required`.
  Handle OpenDataset(hid_t loc,
                     const std::string& path,
                     const std::vector<std::string>& pattern,
                     std::map<std::string, hsize_t>& sizes,
                     const char* dtype,
                     bool required = true) const {
    if (!Exists(loc, path)) {
      if (!required) return {};
      Fail(fmt::format(
          "required dataset {} is missing, expected {} {}", path, PatternText(pattern), dtype));
    }
    Handle ds(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
    if (!ds.Valid())
      Fail(fmt::format("{} is not a dataset, expected {} {}", path, PatternText(pattern), dtype));
    Handle type(H5Dget_type(ds.Id()), H5Tclose);
    const H5T_class_t cls = type.Valid() ? H5Tget_class(type.Id()) : H5T_NO_CLASS;
    if (cls != H5T_INTEGER && cls != H5T_FLOAT && cls != H5T_ENUM) {
      Fail(fmt::format("{} does not hold numbers, expected {}", path, dtype));
    }
    const std::vector<hsize_t> dims = Dims(ds.Id(), path);
    bool ok = dims.size() == pattern.size();
    std::map<std::string, hsize_t> bound = sizes;
    for (size_t i = 0; ok && i < dims.size(); ++i) {
      const std::string& p = pattern[i];
      if (!p.empty() && std::isdigit(static_cast<unsigned char>(p[0]))) {
        ok = dims[i] == std::stoull(p);
      } else {
        auto [it, inserted] = bound.emplace(p, dims[i]);
        ok = inserted || it->second == dims[i];
      }
    }
    if (!ok) {
      std::string with;
      for (const std::string& p : pattern) {
        auto it = sizes.find(p);
        if (it != sizes.end() && with.find(p + " =") == std::string::npos) {
          with += fmt::format("{}{} = {}", with.empty() ? " with " : ", ", p, it->second);
        }
      }
      Fail(fmt::format(
          "{} has shape {}, expected {}{}", path, ShapeText(dims), PatternText(pattern), with));
    }
    sizes = std::move(bound);
    return ds;
  }

  std::vector<hsize_t> Dims(hid_t ds, const std::string& path) const {
    Handle space(H5Dget_space(ds), H5Sclose);
    const int rank = space.Valid() ? H5Sget_simple_extent_ndims(space.Id()) : -1;
    if (rank < 0) Fail(fmt::format("cannot read the shape of {}", path));
    std::vector<hsize_t> dims(rank);
    H5Sget_simple_extent_dims(space.Id(), dims.data(), nullptr);
    return dims;
  }

  // Reads a whole dataset, converting to T (HDF5 converts any numeric dtype).
  template <typename T>
  std::vector<T> ReadAll(hid_t ds, const std::string& path) const {
    hsize_t count = 1;
    for (hsize_t d : Dims(ds, path)) count *= d;
    std::vector<T> out(count);
    if (count > 0 && H5Dread(ds, NativeType<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
      Fail(fmt::format("cannot read {} as {} (damaged or truncated file)", path, TypeName<T>()));
    }
    return out;
  }

  template <typename T>
  std::vector<T> Read(hid_t loc,
                      const std::string& path,
                      const std::vector<std::string>& pattern,
                      std::map<std::string, hsize_t>& sizes) const {
    Handle ds = OpenDataset(loc, path, pattern, sizes, TypeName<T>());
    return ReadAll<T>(ds.Id(), path);
  }

  // Longest fixed-length string attribute read: the schema's strings are names and
  // conventions, so a larger declared size is damage, not a string to allocate.
  static constexpr size_t kMaxStringAttrBytes = 1 << 16;

  bool HasAttr(hid_t loc, const std::string& name) const {
    return H5Aexists(loc, name.c_str()) > 0;
  }

  std::string StringAttr(hid_t loc, const std::string& owner, const std::string& name) const {
    const std::string where =
        owner == "/" ? "root attribute " + name : owner + " attribute " + name;
    if (!HasAttr(loc, name)) Fail(fmt::format("{} is missing", where));
    Handle attr(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose);
    Handle type(attr.Valid() ? H5Aget_type(attr.Id()) : -1, H5Tclose);
    Handle space(attr.Valid() ? H5Aget_space(attr.Id()) : -1, H5Sclose);
    if (!type.Valid() || !space.Valid() || H5Tget_class(type.Id()) != H5T_STRING ||
        H5Sget_simple_extent_npoints(space.Id()) != 1) {
      Fail(fmt::format("{} is not a string", where));
    }
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_cset(mem.Id(), H5Tget_cset(type.Id()));
    if (H5Tis_variable_str(type.Id()) > 0) {
      // The text lives in a global heap collection, which the read driver checks before
      // libhdf5 parses it (hdf5_read_driver.h).
      H5Tset_size(mem.Id(), H5T_VARIABLE);
      char* data = nullptr;
      if (H5Aread(attr.Id(), mem.Id(), &data) < 0 || data == nullptr)
        Fail(fmt::format("cannot read {} (damaged file)", where));
      std::string value(data);
      H5free_memory(data);
      return value;
    }
    // A fixed-length string is read into a buffer of the size its type declares, once that size
    // is plausible and matches what the attribute stores.
    const size_t size = H5Tget_size(type.Id());
    if (size == 0 || size > kMaxStringAttrBytes) {
      Fail(fmt::format("{} is a fixed-length string of {} bytes, expected 1 to {}",
                       where,
                       size,
                       kMaxStringAttrBytes));
    }
    if (H5Aget_storage_size(attr.Id()) != size)
      Fail(fmt::format("cannot read {} (damaged file)", where));
    H5Tset_size(mem.Id(), size + 1);
    std::string value(size + 1, '\0');
    if (H5Aread(attr.Id(), mem.Id(), value.data()) < 0)
      Fail(fmt::format("cannot read {} (damaged file)", where));
    value.resize(std::strlen(value.c_str()));
    return value;
  }

  long long IntAttr(hid_t loc, const std::string& owner, const std::string& name) const {
    const std::string where =
        owner == "/" ? "root attribute " + name : owner + " attribute " + name;
    if (!HasAttr(loc, name)) Fail(fmt::format("{} is missing", where));
    Handle attr(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose);
    Handle type(attr.Valid() ? H5Aget_type(attr.Id()) : -1, H5Tclose);
    Handle space(attr.Valid() ? H5Aget_space(attr.Id()) : -1, H5Sclose);
    if (!type.Valid() || !space.Valid() || H5Tget_class(type.Id()) != H5T_INTEGER ||
        H5Sget_simple_extent_npoints(space.Id()) != 1) {
      Fail(fmt::format("{} is not an integer", where));
    }
    long long value = 0;
    if (H5Aread(attr.Id(), H5T_NATIVE_LLONG, &value) < 0)
      Fail(fmt::format("cannot read {} (damaged file)", where));
    return value;
  }

  Hdf5Header Header() const {
    if (!HasAttr(Root(), "lt3d_schema_version")) {
      Fail("not an lt3d file (root attribute lt3d_schema_version is missing)");
    }
    Hdf5Header h;
    const long long version = IntAttr(Root(), "/", "lt3d_schema_version");
    if (version < 1 || version > kHdf5SchemaVersion) {
      Fail(fmt::format("lt3d_schema_version is {}, this build reads versions 1 to {}",
                       version,
                       kHdf5SchemaVersion));
    }
    h.schema_version = static_cast<int>(version);
    h.kind = StringAttr(Root(), "/", "kind");
    h.source_format =
        HasAttr(Root(), "source_format") ? StringAttr(Root(), "/", "source_format") : "";
    h.name = HasAttr(Root(), "name") ? StringAttr(Root(), "/", "name") : "";
    return h;
  }

  Hdf5Header ExpectKind(const std::string& kind) const {
    Hdf5Header h = Header();
    if (h.kind != kind)
      Fail(fmt::format("root attribute kind is \"{}\", expected \"{}\"", h.kind, kind));
    return h;
  }

 private:
  static std::string PatternText(const std::vector<std::string>& pattern) {
    std::string s = "(";
    for (size_t i = 0; i < pattern.size(); ++i) s += (i ? ", " : "") + pattern[i];
    if (pattern.size() == 1) s += ",";
    return s + ")";
  }

  std::string file_;
  std::shared_ptr<Handle> root_;
};

// Reads /tracks; `sizes` may already hold T (the sequence's frame count).
TrackSet ReadTrackGroup(const Reader& r,
                        std::map<std::string, hsize_t>& sizes,
                        QueryMode* mode,
                        std::vector<float>* occlusion_score) {
  Handle group = r.OpenGroup(r.Root(), "/tracks");
  const hid_t g = group.Id();
  TrackSet tracks;
  tracks.xyz = r.Read<float>(g, "/tracks/xyz", {"N", "T", "3"}, sizes);
  tracks.num_tracks = static_cast<int>(sizes.at("N"));
  tracks.num_frames = static_cast<int>(sizes.at("T"));
  tracks.uv = r.Read<float>(g, "/tracks/uv", {"N", "T", "2"}, sizes);
  tracks.occluded = r.Read<uint8_t>(g, "/tracks/occluded", {"N", "T"}, sizes);
  tracks.valid = r.Read<uint8_t>(g, "/tracks/valid", {"N", "T"}, sizes);
  tracks.query_frame = r.Read<int32_t>(g, "/tracks/query_frame", {"N"}, sizes);
  tracks.query_xyz = r.Read<float>(g, "/tracks/query_xyz", {"N", "3"}, sizes);
  tracks.query_uv = r.Read<float>(g, "/tracks/query_uv", {"N", "2"}, sizes);
  for (int32_t q : tracks.query_frame) {
    if (q < -1 || q >= tracks.num_frames) {
      r.Fail(fmt::format(
          "/tracks/query_frame holds {}, expected -1 (never visible) or a frame in [0, {})",
          q,
          tracks.num_frames));
    }
  }
  if (mode != nullptr) {
    *mode = QueryMode::kFirst;
    if (r.HasAttr(g, "query_mode")) {
      const std::string text = r.StringAttr(g, "/tracks", "query_mode");
      if (text != "first" && text != "strided") {
        r.Fail(fmt::format(
            "/tracks attribute query_mode is \"{}\", expected \"first\" or \"strided\"", text));
      }
      *mode = ParseQueryMode(text);
    }
  }
  if (occlusion_score != nullptr) {
    Handle ds = r.OpenDataset(g, "/tracks/occlusion_score", {"N", "T"}, sizes, "float32", false);
    if (ds.Valid()) *occlusion_score = r.ReadAll<float>(ds.Id(), "/tracks/occlusion_score");
  }
  return tracks;
}

// One frame dataset of a sequence file and how its chunks can be decoded.
struct FrameDataset {
  Handle ds;
  const char* name = "";
  int cv_type = 0;
  hid_t mem_type = -1;
  int channels = 1;
  // Set when each chunk is one frame stored in the native dtype with no filters other than
  // shuffle and deflate (what WriteSequenceHdf5 writes): such chunks are fetched raw under the
  // HDF5 lock and decompressed outside it, so threads loading frames decode in parallel.
  bool raw_chunks = false;
  int shuffle_index = -1, deflate_index = -1;  // position in the filter pipeline, -1 = absent
};

FrameDataset InspectFrameDataset(
    Handle ds, const char* name, int cv_type, hid_t mem_type, int channels, int height, int width) {
  FrameDataset d;
  d.ds = std::move(ds);
  d.name = name;
  d.cv_type = cv_type;
  d.mem_type = mem_type;
  d.channels = channels;
  if (!d.ds.Valid()) return d;
  Handle type(H5Dget_type(d.ds.Id()), H5Tclose);
  Handle dcpl(H5Dget_create_plist(d.ds.Id()), H5Pclose);
  if (!type.Valid() || !dcpl.Valid() || H5Tequal(type.Id(), mem_type) <= 0 ||
      H5Pget_layout(dcpl.Id()) != H5D_CHUNKED) {
    return d;
  }
  const int rank = channels > 1 ? 4 : 3;
  std::vector<hsize_t> chunk(rank);
  if (H5Pget_chunk(dcpl.Id(), rank, chunk.data()) != rank || chunk[0] != 1 ||
      chunk[1] != static_cast<hsize_t>(height) || chunk[2] != static_cast<hsize_t>(width)) {
    return d;
  }
  const int num_filters = H5Pget_nfilters(dcpl.Id());
  for (int i = 0; i < num_filters; ++i) {
    unsigned flags = 0, config = 0;
    size_t num_values = 0;
    const H5Z_filter_t filter = H5Pget_filter2(
        dcpl.Id(), static_cast<unsigned>(i), &flags, &num_values, nullptr, 0, nullptr, &config);
    if (filter == H5Z_FILTER_SHUFFLE && d.shuffle_index < 0 && d.deflate_index < 0) {
      d.shuffle_index = i;
    } else if (filter == H5Z_FILTER_DEFLATE && d.deflate_index < 0) {
      d.deflate_index = i;
    } else {
      return d;
    }
  }
  d.raw_chunks = true;
  return d;
}

// Frames of a sequence file, read one frame (one hyperslab or one chunk) per dataset on demand.
// Keeps the file and its frame datasets open for its lifetime; HDF5 calls hold the HDF5 lock.
class Hdf5Frames : public FrameSource {
 public:
  Hdf5Frames(std::string file,
             std::shared_ptr<Handle> root,
             int num_frames,
             int height,
             int width,
             std::vector<FrameDataset> datasets)
      : file_(std::move(file)),
        root_(std::move(root)),
        num_frames_(num_frames),
        height_(height),
        width_(width),
        datasets_(std::move(datasets)) {}

  ~Hdf5Frames() override {
    Hdf5Lock lock;
    for (FrameDataset& d : datasets_) d.ds.Reset();
    root_.reset();
  }

  int NumFrames() const override { return num_frames_; }

  // Datasets in the order rgb, depth, mask, normals; absent optional ones are invalid handles.
  FrameData Load(int t) const override {
    LT3D_CHECK_INPUT(t >= 0 && t < num_frames_,
                     InvalidArgument,
                     "{}: frame {} requested, the file has {} frames",
                     file_,
                     t,
                     num_frames_);
    FrameData f;
    cv::Mat* outputs[4] = {&f.rgb, &f.depth, &f.mask, &f.normals};
    for (size_t i = 0; i < datasets_.size(); ++i) {
      if (datasets_[i].ds.Valid()) *outputs[i] = ReadFrame(datasets_[i], t);
    }
    return f;
  }

 private:
  [[noreturn]] void Damaged(const FrameDataset& d, int t, const char* why) const {
    throw FormatError(fmt::format("{}: cannot read frame {} of {} ({})", file_, t, d.name, why));
  }

  cv::Mat ReadFrame(const FrameDataset& d, int t) const {
    cv::Mat m(height_, width_, d.cv_type);
    const size_t frame_bytes = m.total() * m.elemSize();
    std::vector<hsize_t> start = {static_cast<hsize_t>(t), 0, 0};
    std::vector<hsize_t> count = {1, static_cast<hsize_t>(height_), static_cast<hsize_t>(width_)};
    if (d.channels > 1) {
      start.push_back(0);
      count.push_back(static_cast<hsize_t>(d.channels));
    }
    std::vector<uint8_t> chunk;
    uint32_t filter_mask = 0;
    {
      Hdf5Lock lock;
      hsize_t stored_bytes = 0;
      // A chunk never written has no storage; the hyperslab read below yields the fill value.
      if (d.raw_chunks && H5Dget_chunk_storage_size(d.ds.Id(), start.data(), &stored_bytes) >= 0 &&
          stored_bytes > 0) {
        chunk.resize(stored_bytes);
        if (H5Dread_chunk(d.ds.Id(), H5P_DEFAULT, start.data(), &filter_mask, chunk.data()) < 0) {
          Damaged(d, t, "damaged or truncated file");
        }
      } else {
        Handle file_space(H5Dget_space(d.ds.Id()), H5Sclose);
        Handle mem_space(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr),
                         H5Sclose);
        const bool ok =
            file_space.Valid() && mem_space.Valid() &&
            H5Sselect_hyperslab(
                file_space.Id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) >=
                0 &&
            H5Dread(d.ds.Id(), d.mem_type, mem_space.Id(), file_space.Id(), H5P_DEFAULT, m.data) >=
                0;
        if (!ok) Damaged(d, t, "damaged or truncated file");
        return m;
      }
    }
    // Undo the pipeline in reverse: inflate, then unshuffle. A set bit in filter_mask means
    // HDF5 skipped that filter for this chunk (e.g. deflate when it did not shrink the data).
    auto applied = [&](int index) { return index >= 0 && (filter_mask & (1u << index)) == 0; };
    std::vector<uint8_t> inflated;
    const std::vector<uint8_t>* bytes = &chunk;
    if (applied(d.deflate_index)) {
      inflated.resize(frame_bytes);
      uLongf out_bytes = static_cast<uLongf>(frame_bytes);
      if (uncompress(inflated.data(), &out_bytes, chunk.data(), static_cast<uLong>(chunk.size())) !=
              Z_OK ||
          out_bytes != frame_bytes) {
        Damaged(d, t, "corrupt compressed data");
      }
      bytes = &inflated;
    }
    if (bytes->size() != frame_bytes) Damaged(d, t, "chunk of the wrong size");
    const size_t element_bytes = m.elemSize1();
    if (applied(d.shuffle_index) && element_bytes > 1) {
      // Shuffled chunks store byte k of every element, then byte k + 1, ...
      const size_t n = frame_bytes / element_bytes;
      for (size_t k = 0; k < element_bytes; ++k) {
        const uint8_t* plane = bytes->data() + k * n;
        for (size_t i = 0; i < n; ++i) m.data[i * element_bytes + k] = plane[i];
      }
    } else {
      std::memcpy(m.data, bytes->data(), frame_bytes);
    }
    return m;
  }

  std::string file_;
  std::shared_ptr<Handle> root_;
  int num_frames_, height_, width_;
  std::vector<FrameDataset> datasets_;
};

}  // namespace

std::recursive_mutex& Hdf5Mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

std::string Hdf5WriteOptions::Check() const {
  if (gzip_level < 0 || gzip_level > 9)
    return fmt::format("gzip_level is {}, expected 0 to 9", gzip_level);
  return "";
}

std::string QueryModeName(QueryMode mode) {
  return mode == QueryMode::kStrided ? "strided" : "first";
}

QueryMode ParseQueryMode(const std::string& text) {
  if (text == "first") return QueryMode::kFirst;
  if (text == "strided") return QueryMode::kStrided;
  throw FormatError(fmt::format("query mode \"{}\", expected \"first\" or \"strided\"", text));
}

void WriteSequenceHdf5(const fs::path& path, const Sequence& seq, const Hdf5WriteOptions& options) {
  const std::string file = path.string();
  CheckOptions(file, options);
  const std::string why = seq.Validate();
  LT3D_CHECK_INPUT(
      why.empty(), InvalidArgument, "{}: cannot write sequence {}: {}", file, seq.name, why);
  LT3D_CHECK_INPUT(seq.width > 0 && seq.height > 0,
                   InvalidArgument,
                   "{}: cannot write sequence {}: image size {}x{}",
                   file,
                   seq.name,
                   seq.width,
                   seq.height);
  const int num_frames = seq.NumFrames();
  const hsize_t T = static_cast<hsize_t>(num_frames), H = static_cast<hsize_t>(seq.height),
                W = static_cast<hsize_t>(seq.width);

  AtomicFile out(path);
  Hdf5Lock lock;
  Writer w(path, out.TempPath());
  w.RootAttrs("sequence", seq.source_format, seq.name);

  {
    Handle camera = w.CreateGroup(w.Root(), "camera");
    w.IntAttr(camera.Id(), "width", seq.width);
    w.IntAttr(camera.Id(), "height", seq.height);
    std::vector<double> K(9 * T), cam_from_world(16 * T);
    for (int t = 0; t < num_frames; ++t) {
      // Row-major, as numpy reads it.
      const Eigen::Matrix3d k = seq.cameras[t].intrinsics.Matrix();
      const Eigen::Matrix4d m = seq.cameras[t].cam_from_world.Matrix();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) K[9 * t + 3 * r + c] = k(r, c);
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) cam_from_world[16 * t + 4 * r + c] = m(r, c);
    }
    w.Array(camera.Id(), "K", {T, 3, 3}, K.data(), 0);
    w.Array(camera.Id(), "cam_from_world", {T, 4, 4}, cam_from_world.data(), 0);
  }

  if (seq.gt) WriteTrackGroup(w, *seq.gt, seq.query_mode, nullptr, options.gzip_level);

  Handle frames = w.CreateGroup(w.Root(), "frames");
  std::optional<Progress> progress;
  if (!options.progress_label.empty()) progress.emplace(options.progress_label, num_frames);
  Handle rgb, depth, mask, normals;
  if (num_frames == 0) {
    rgb = w.CreateDataset<uint8_t>(frames.Id(), "rgb", {T, H, W, 3}, {}, 0);
  }
  for (int t = 0; t < num_frames; ++t) {
    const FrameData f = lock.Unlocked([&] { return seq.Frame(t); });
    auto check = [&](const cv::Mat& m, int type, const char* what, const char* type_name) {
      LT3D_CHECK_INPUT(m.type() == type && m.rows == seq.height && m.cols == seq.width,
                       InvalidArgument,
                       "{}: frame {} of {}: {} is {}x{} of OpenCV type {}, expected {}x{} {}",
                       file,
                       t,
                       seq.name,
                       what,
                       m.cols,
                       m.rows,
                       m.type(),
                       seq.width,
                       seq.height,
                       type_name);
    };
    if (t == 0) {
      // Frame 0 decides which optional images the sequence has; every frame must then have them.
      rgb = w.CreateDataset<uint8_t>(
          frames.Id(), "rgb", {T, H, W, 3}, {1, H, W, 3}, options.gzip_level);
      if (!f.depth.empty())
        depth =
            w.CreateDataset<float>(frames.Id(), "depth", {T, H, W}, {1, H, W}, options.gzip_level);
      if (!f.mask.empty())
        mask =
            w.CreateDataset<int32_t>(frames.Id(), "mask", {T, H, W}, {1, H, W}, options.gzip_level);
      if (!f.normals.empty())
        normals = w.CreateDataset<float>(
            frames.Id(), "normals", {T, H, W, 3}, {1, H, W, 3}, options.gzip_level);
    }
    check(f.rgb, CV_8UC3, "rgb", "CV_8UC3");
    w.Frame(rgb.Id(), "/frames/rgb", t, H5T_NATIVE_UINT8, Continuous(f.rgb).data);
    if (depth.Valid()) {
      check(f.depth, CV_32FC1, "depth", "CV_32FC1");
      w.Frame(depth.Id(), "/frames/depth", t, H5T_NATIVE_FLOAT, Continuous(f.depth).data);
    }
    if (mask.Valid()) {
      check(f.mask, CV_32SC1, "mask", "CV_32SC1");
      w.Frame(mask.Id(), "/frames/mask", t, H5T_NATIVE_INT32, Continuous(f.mask).data);
    }
    if (normals.Valid()) {
      check(f.normals, CV_32FC3, "normals", "CV_32FC3");
      w.Frame(normals.Id(), "/frames/normals", t, H5T_NATIVE_FLOAT, Continuous(f.normals).data);
    }
    if (progress) progress->Tick();
  }
  rgb.Reset();
  depth.Reset();
  mask.Reset();
  normals.Reset();
  frames.Reset();
  w.Finish();
  out.Commit();
}

Sequence ReadSequenceHdf5(const fs::path& path, const SequenceReadOptions& options) {
  Hdf5Lock lock;
  Reader r(path);
  const Hdf5Header h = r.ExpectKind("sequence");
  Sequence seq;
  seq.name = h.name;
  seq.source_format = h.source_format;

  std::map<std::string, hsize_t> sizes;
  {
    Handle camera = r.OpenGroup(r.Root(), "/camera");
    const long long width = r.IntAttr(camera.Id(), "/camera", "width");
    const long long height = r.IntAttr(camera.Id(), "/camera", "height");
    if (width <= 0 || height <= 0 || width > (1 << 20) || height > (1 << 20)) {
      r.Fail(
          fmt::format("/camera attributes width, height are {}, {}, expected positive image sizes",
                      width,
                      height));
    }
    seq.width = static_cast<int>(width);
    seq.height = static_cast<int>(height);
    sizes["W"] = static_cast<hsize_t>(width);
    sizes["H"] = static_cast<hsize_t>(height);
    const std::vector<double> K = r.Read<double>(camera.Id(), "/camera/K", {"T", "3", "3"}, sizes);
    const std::vector<double> cam_from_world =
        r.Read<double>(camera.Id(), "/camera/cam_from_world", {"T", "4", "4"}, sizes);
    const int num_frames = static_cast<int>(sizes.at("T"));
    seq.cameras.resize(num_frames);
    for (int t = 0; t < num_frames; ++t) {
      const Eigen::Matrix3d k =
          Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&K[9 * t]);
      const Eigen::Matrix4d m =
          Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(&cam_from_world[16 * t]);
      seq.cameras[t].intrinsics = Intrinsics::FromMatrix(k, seq.width, seq.height);
      // A zero focal length or a NaN pose would otherwise surface as NaN metrics far from here.
      const std::string why = seq.cameras[t].intrinsics.Validate();
      if (!why.empty()) r.Fail(fmt::format("/camera/K of frame {}: {}", t, why));
      if (!m.allFinite()) r.Fail(fmt::format("/camera/cam_from_world of frame {} is not finite", t));
      seq.cameras[t].cam_from_world = Rigid3::FromMatrix(m);
    }
  }

  Handle frames = r.OpenGroup(r.Root(), "/frames");
  Handle rgb = r.OpenDataset(frames.Id(), "/frames/rgb", {"T", "H", "W", "3"}, sizes, "uint8");
  Handle depth =
      r.OpenDataset(frames.Id(), "/frames/depth", {"T", "H", "W"}, sizes, "float32", false);
  Handle mask = r.OpenDataset(frames.Id(), "/frames/mask", {"T", "H", "W"}, sizes, "int32", false);
  Handle normals =
      r.OpenDataset(frames.Id(), "/frames/normals", {"T", "H", "W", "3"}, sizes, "float32", false);

  if (r.Exists(r.Root(), "/tracks")) seq.gt = ReadTrackGroup(r, sizes, &seq.query_mode, nullptr);

  std::vector<FrameDataset> datasets;
  datasets.push_back(InspectFrameDataset(
      std::move(rgb), "/frames/rgb", CV_8UC3, H5T_NATIVE_UINT8, 3, seq.height, seq.width));
  datasets.push_back(InspectFrameDataset(
      std::move(depth), "/frames/depth", CV_32FC1, H5T_NATIVE_FLOAT, 1, seq.height, seq.width));
  datasets.push_back(InspectFrameDataset(
      std::move(mask), "/frames/mask", CV_32SC1, H5T_NATIVE_INT32, 1, seq.height, seq.width));
  datasets.push_back(InspectFrameDataset(
      std::move(normals), "/frames/normals", CV_32FC3, H5T_NATIVE_FLOAT, 3, seq.height, seq.width));
  if (!options.mask) datasets[2].ds.Reset();
  if (!options.normals) datasets[3].ds.Reset();
  seq.frames = std::make_shared<Hdf5Frames>(
      r.File(), r.SharedRoot(), seq.NumFrames(), seq.height, seq.width, std::move(datasets));
  return seq;
}

void WritePredictionHdf5(const fs::path& path,
                         const Prediction& prediction,
                         const std::string& video_name,
                         const Hdf5WriteOptions& options) {
  const std::string file = path.string();
  CheckOptions(file, options);
  CheckTracksForWrite(file, prediction.tracks, "prediction");
  const size_t nt =
      static_cast<size_t>(prediction.tracks.num_tracks) * prediction.tracks.num_frames;
  LT3D_CHECK_INPUT(prediction.occlusion_score.empty() || prediction.occlusion_score.size() == nt,
                   InvalidArgument,
                   "{}: cannot write prediction: occlusion_score has {} values, expected N*T = {}",
                   file,
                   prediction.occlusion_score.size(),
                   nt);
  AtomicFile out(path);
  Hdf5Lock lock;
  Writer w(path, out.TempPath());
  w.RootAttrs("prediction", prediction.method, video_name);
  w.StringAttr(w.Root(), "method", prediction.method);
  WriteTrackGroup(
      w, prediction.tracks, options.query_mode, &prediction.occlusion_score, options.gzip_level);
  w.Finish();
  out.Commit();
}

Prediction ReadPredictionHdf5(const fs::path& path, std::string* video_name) {
  Hdf5Lock lock;
  Reader r(path);
  const Hdf5Header h = r.ExpectKind("prediction");
  Prediction p;
  p.method =
      r.HasAttr(r.Root(), "method") ? r.StringAttr(r.Root(), "/", "method") : h.source_format;
  std::map<std::string, hsize_t> sizes;
  p.tracks = ReadTrackGroup(r, sizes, nullptr, &p.occlusion_score);
  if (video_name != nullptr) *video_name = h.name;
  return p;
}

TrackSet ReadTrackSetHdf5(const fs::path& path, QueryMode* query_mode) {
  Hdf5Lock lock;
  Reader r(path);
  const Hdf5Header h = r.Header();
  if (h.kind != "sequence" && h.kind != "prediction") {
    r.Fail(fmt::format("root attribute kind is \"{}\", expected \"sequence\" or \"prediction\"",
                       h.kind));
  }
  std::map<std::string, hsize_t> sizes;
  if (h.kind == "sequence") {
    if (!r.Exists(r.Root(), "/tracks"))
      r.Fail("the sequence has no GT tracks (group /tracks is missing)");
    // A sequence's tracks must span its frames.
    Handle camera = r.OpenGroup(r.Root(), "/camera");
    r.OpenDataset(camera.Id(), "/camera/K", {"T", "3", "3"}, sizes, "float64");
  }
  return ReadTrackGroup(r, sizes, query_mode, nullptr);
}

void WriteSceneFlowPairsHdf5(const fs::path& path,
                             const std::vector<SceneFlowPair>& pairs,
                             const Hdf5WriteOptions& options) {
  const std::string file = path.string();
  CheckOptions(file, options);
  for (size_t i = 0; i < pairs.size(); ++i) {
    const SceneFlowPair& p = pairs[i];
    const auto n1 = p.pc1.rows(), n2 = p.pc2.rows();
    auto fail = [&](const std::string& what) {
      throw InvalidArgument(
          fmt::format("{}: cannot write scene-flow pair {} ({}): {}", file, i, p.name, what));
    };
    if (p.flow.rows() != n1) fail(fmt::format("flow has {} rows, pc1 {}", p.flow.rows(), n1));
    if (p.rgb1.rows() != 0 && p.rgb1.rows() != n1)
      fail(fmt::format("rgb1 has {} rows, pc1 {}", p.rgb1.rows(), n1));
    if (p.rgb2.rows() != 0 && p.rgb2.rows() != n2)
      fail(fmt::format("rgb2 has {} rows, pc2 {}", p.rgb2.rows(), n2));
    if (!p.valid.empty() && static_cast<Eigen::Index>(p.valid.size()) != n1) {
      fail(fmt::format("valid has {} values, pc1 {} points", p.valid.size(), n1));
    }
  }
  AtomicFile out(path);
  Hdf5Lock lock;
  Writer w(path, out.TempPath());
  w.RootAttrs("sceneflow", "", "");
  w.IntAttr(w.Root(), "num_pairs", static_cast<int32_t>(pairs.size()));
  Handle all = w.CreateGroup(w.Root(), "pairs");
  const int level = options.gzip_level;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const SceneFlowPair& p = pairs[i];
    Handle g = w.CreateGroup(all.Id(), fmt::format("{:06d}", i));
    w.StringAttr(g.Id(), "name", p.name);
    const hsize_t n1 = static_cast<hsize_t>(p.pc1.rows()), n2 = static_cast<hsize_t>(p.pc2.rows());
    w.Array(g.Id(), "pc1", {n1, 3}, p.pc1.data(), level);
    w.Array(g.Id(), "flow", {n1, 3}, p.flow.data(), level);
    w.Array(g.Id(), "pc2", {n2, 3}, p.pc2.data(), level);
    if (p.rgb1.rows() > 0) w.Array(g.Id(), "rgb1", {n1, 3}, p.rgb1.data(), level);
    if (p.rgb2.rows() > 0) w.Array(g.Id(), "rgb2", {n2, 3}, p.rgb2.data(), level);
    if (!p.valid.empty()) w.Array(g.Id(), "valid", {n1}, p.valid.data(), level);
    if (p.intrinsics.fx != 0) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = p.intrinsics.Matrix();
      Handle k = w.CreateDataset<double>(g.Id(), "K", {3, 3}, {}, 0);
      w.Check(H5Dwrite(k.Id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, K.data()), "K");
      w.IntAttr(k.Id(), "width", p.intrinsics.width);
      w.IntAttr(k.Id(), "height", p.intrinsics.height);
    }
  }
  all.Reset();
  w.Finish();
  out.Commit();
}

std::vector<SceneFlowPair> ReadSceneFlowPairsHdf5(const fs::path& path) {
  Hdf5Lock lock;
  Reader r(path);
  r.ExpectKind("sceneflow");
  const long long num_pairs = r.IntAttr(r.Root(), "/", "num_pairs");
  if (num_pairs < 0)
    r.Fail(fmt::format("root attribute num_pairs is {}, expected >= 0", num_pairs));
  std::vector<SceneFlowPair> pairs;
  if (num_pairs == 0) return pairs;
  Handle all = r.OpenGroup(r.Root(), "/pairs");
  for (long long i = 0; i < num_pairs; ++i) {
    const std::string gname = fmt::format("/pairs/{:06d}", i);
    Handle g = r.OpenGroup(r.Root(), gname);
    SceneFlowPair p;
    p.name = r.HasAttr(g.Id(), "name") ? r.StringAttr(g.Id(), gname, "name") : "";
    std::map<std::string, hsize_t> sizes;
    using Rows = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
    auto read_points = [&](const char* name, const char* rows, bool required, Rows& out) {
      const std::string full = gname + "/" + name;
      Handle ds = r.OpenDataset(g.Id(), full, {rows, "3"}, sizes, "float32", required);
      if (!ds.Valid()) return;
      const std::vector<float> v = r.ReadAll<float>(ds.Id(), full);
      out = Eigen::Map<const Rows>(v.data(), static_cast<Eigen::Index>(v.size() / 3), 3);
    };
    read_points("pc1", "N1", true, p.pc1);
    read_points("flow", "N1", true, p.flow);
    read_points("pc2", "N2", true, p.pc2);
    read_points("rgb1", "N1", false, p.rgb1);
    read_points("rgb2", "N2", false, p.rgb2);
    Handle valid = r.OpenDataset(g.Id(), gname + "/valid", {"N1"}, sizes, "uint8", false);
    if (valid.Valid()) p.valid = r.ReadAll<uint8_t>(valid.Id(), gname + "/valid");
    Handle k = r.OpenDataset(g.Id(), gname + "/K", {"3", "3"}, sizes, "float64", false);
    if (k.Valid()) {
      const std::vector<double> K = r.ReadAll<double>(k.Id(), gname + "/K");
      const std::string kname = gname + "/K";
      p.intrinsics = Intrinsics::FromMatrix(
          Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(K.data()),
          static_cast<int>(r.IntAttr(k.Id(), kname, "width")),
          static_cast<int>(r.IntAttr(k.Id(), kname, "height")));
    }
    pairs.push_back(std::move(p));
  }
  return pairs;
}

Hdf5Header ReadHdf5Header(const fs::path& path) {
  Hdf5Lock lock;
  Reader r(path);
  return r.Header();
}

bool IsLt3dHdf5(const fs::path& path) {
  Hdf5Lock lock;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || H5Fis_hdf5(path.c_str()) <= 0) return false;
  Handle root(OpenHdf5ForReading(path.string()), H5Fclose);
  return root.Valid() && H5Aexists(root.Id(), "lt3d_schema_version") > 0;
}

}  // namespace lt3d
