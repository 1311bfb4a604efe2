#include "core/npz.h"

#include <zip.h>

#include <algorithm>
#include <fstream>
#include <mutex>
#include <set>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

constexpr char kSuffix[] = ".npy";
constexpr size_t kSuffixSize = 4;

std::string ZipErrorString(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string message = zip_error_strerror(&error);
  zip_error_fini(&error);
  return message;
}

}  // namespace

struct NpzReader::Impl {
  fs::path path;
  zip_t* archive = nullptr;
  std::vector<std::string> keys;
  std::vector<zip_uint64_t> indices;  // archive index of keys[i]
  std::mutex mutex;                   // libzip archives are not safe for concurrent use

  ~Impl() {
    if (archive) zip_discard(archive);
  }
};

NpzReader::NpzReader(const fs::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  const std::string name = path.string();
  {
    // Distinguish "cannot read" (IoError) from "not a zip" (FormatError) before libzip does.
    std::ifstream probe(path, std::ios::binary);
    LT3D_CHECK_INPUT(
        probe.good() && !fs::is_directory(path), IoError, "{}: cannot open for reading", name);
  }
  int code = 0;
  // ZIP_CHECKCONS makes libzip cross-check the central directory against the local headers,
  // so that a corrupted archive fails here rather than on some later read.
  impl_->archive = zip_open(name.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code);
  if (!impl_->archive) {
    if (code == ZIP_ER_OPEN || code == ZIP_ER_READ || code == ZIP_ER_MEMORY) {
      throw IoError(fmt::format("{}: cannot open ({})", name, ZipErrorString(code)));
    }
    throw FormatError(fmt::format(
        "{}: not a valid npz archive (expected a zip file: {})", name, ZipErrorString(code)));
  }
  zip_int64_t count = zip_get_num_entries(impl_->archive, 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    const char* member = zip_get_name(impl_->archive, static_cast<zip_uint64_t>(i), 0);
    if (!member) continue;
    std::string member_name(member);
    if (member_name.size() <= kSuffixSize ||
        member_name.compare(member_name.size() - kSuffixSize, kSuffixSize, kSuffix) != 0) {
      continue;
    }
    std::string key = member_name.substr(0, member_name.size() - kSuffixSize);
    LT3D_CHECK_INPUT(std::find(impl_->keys.begin(), impl_->keys.end(), key) == impl_->keys.end(),
                     FormatError,
                     "{}: member '{}' appears twice (expected unique keys)",
                     name,
                     member_name);
    impl_->keys.push_back(std::move(key));
    impl_->indices.push_back(static_cast<zip_uint64_t>(i));
  }
}

NpzReader::~NpzReader() = default;
NpzReader::NpzReader(NpzReader&&) noexcept = default;
NpzReader& NpzReader::operator=(NpzReader&&) noexcept = default;

const fs::path& NpzReader::Path() const {
  LT3D_ASSERT(impl_);
  return impl_->path;
}

std::vector<std::string> NpzReader::Keys() const {
  LT3D_ASSERT(impl_);
  return impl_->keys;
}

bool NpzReader::Has(const std::string& key) const {
  LT3D_ASSERT(impl_);
  return std::find(impl_->keys.begin(), impl_->keys.end(), key) != impl_->keys.end();
}

NpyArray NpzReader::Read(const std::string& key) const {
  LT3D_ASSERT(impl_);
  const std::string name = impl_->path.string();
  auto it = std::find(impl_->keys.begin(), impl_->keys.end(), key);
  LT3D_CHECK_INPUT(it != impl_->keys.end(), FormatError, "{}: lacks key '{}'", name, key);
  zip_uint64_t index = impl_->indices[static_cast<size_t>(it - impl_->keys.begin())];
  const std::string what = fmt::format("{}: key '{}'", name, key);

  std::lock_guard<std::mutex> lock(impl_->mutex);
  zip_stat_t stat;
  zip_stat_init(&stat);
  LT3D_CHECK_INPUT(
      zip_stat_index(impl_->archive, index, 0, &stat) == 0 && (stat.valid & ZIP_STAT_SIZE),
      FormatError,
      "{}: cannot read the member's size ({})",
      what,
      zip_strerror(impl_->archive));
  zip_file_t* file = zip_fopen_index(impl_->archive, index, 0);
  LT3D_CHECK_INPUT(
      file, FormatError, "{}: cannot open the member ({})", what, zip_strerror(impl_->archive));
  // The directory's size is untrusted: grow the buffer only as data actually arrive, and fail
  // as soon as they exceed the announced size.
  std::string bytes;
  bytes.reserve(static_cast<size_t>(std::min<zip_uint64_t>(stat.size, zip_uint64_t{1} << 26)));
  char chunk[1 << 16];
  while (true) {
    zip_int64_t n = zip_fread(file, chunk, sizeof(chunk));
    if (n < 0) {
      std::string message = zip_file_strerror(file);
      zip_fclose(file);
      throw FormatError(fmt::format("{}: cannot decompress the member ({})", what, message));
    }
    if (n == 0) break;
    bytes.append(chunk, static_cast<size_t>(n));
    if (bytes.size() > stat.size) {
      zip_fclose(file);
      throw FormatError(fmt::format(
          "{}: member holds more than the {} bytes its header announces", what, stat.size));
    }
  }
  zip_fclose(file);
  LT3D_CHECK_INPUT(bytes.size() == stat.size,
                   FormatError,
                   "{}: truncated member ({} of {} bytes)",
                   what,
                   bytes.size(),
                   stat.size);
  return ParseNpy(bytes, what);
}

NpyArray NpzReader::ReadExpect(const std::string& key, const ShapePattern& pattern) const {
  NpyArray array = Read(key);
  const std::string what = fmt::format("{}: key '{}'", impl_->path.string(), key);
  ExpectNumeric(array, what);
  ExpectShape(array, pattern, what);
  return array;
}

void WriteNpz(const fs::path& path,
              const std::vector<std::pair<std::string, NpyArray>>& arrays,
              bool compress) {
  const std::string name = path.string();
  std::set<std::string> seen;
  for (const auto& [key, array] : arrays) {
    LT3D_CHECK_INPUT(!key.empty() && key.find('\0') == std::string::npos,
                     InvalidArgument,
                     "{}: npz key '{}' is not a valid name",
                     name,
                     key);
    LT3D_CHECK_INPUT(
        seen.insert(key).second, InvalidArgument, "{}: npz key '{}' given twice", name, key);
  }
  if (arrays.empty()) {
    // libzip deletes an archive left empty, but np.savez writes a valid empty zip: the bare
    // 22-byte end-of-central-directory record.
    std::string empty(22, '\0');
    empty[0] = 'P';
    empty[1] = 'K';
    empty[2] = 5;
    empty[3] = 6;
    WriteFileAtomic(path, empty);
    return;
  }

  AtomicFile out(path);
  int code = 0;
  zip_t* archive = zip_open(out.TempPath().c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  LT3D_CHECK_INPUT(archive, IoError, "{}: cannot create ({})", name, ZipErrorString(code));
  // libzip reads the member buffers only in zip_close, so they must outlive it.
  std::vector<std::string> members;
  members.reserve(arrays.size());
  auto fail = [&](const std::string& what) {
    std::string message = fmt::format("{}: {} ({})", name, what, zip_strerror(archive));
    zip_discard(archive);
    throw IoError(message);
  };
  for (const auto& [key, array] : arrays) {
    members.push_back(SerializeNpy(array));
    const std::string& bytes = members.back();
    zip_source_t* source = zip_source_buffer(archive, bytes.data(), bytes.size(), 0);
    if (!source) fail(fmt::format("cannot add key '{}'", key));
    zip_int64_t index = zip_file_add(archive, (key + kSuffix).c_str(), source, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(source);
      fail(fmt::format("cannot add key '{}'", key));
    }
    if (zip_set_file_compression(archive,
                                 static_cast<zip_uint64_t>(index),
                                 compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE,
                                 0) != 0) {
      fail(fmt::format("cannot set the compression of key '{}'", key));
    }
  }
  if (zip_close(archive) != 0) fail("cannot write the archive");
  out.Commit();
}

}  // namespace lt3d
