// NumPy .npz archives (zip files of "<key>.npy" members, as written by np.savez and
// np.savez_compressed), read and written with libzip. Stored and deflated members are read;
// zip64 members (numpy writes them for large arrays) are handled by libzip.
//
// Error conventions: a missing file is an IoError; a file that is not a zip archive, a missing
// key or a malformed member is a FormatError whose message names the file and the key. Callers
// that need a particular shape use ReadExpect (or ExpectShape from npy.h on the result of Read)
// so that a wrong shape reports as "anno.npz: key 'trajs_2d': shape (3, 4) (expected (*, *, 2))".
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/npy.h"

namespace lt3d {

class NpzReader {
 public:
  // Opens the archive and lists its members; the file stays open until destruction.
  explicit NpzReader(const std::filesystem::path& path);
  ~NpzReader();
  NpzReader(NpzReader&&) noexcept;
  NpzReader& operator=(NpzReader&&) noexcept;
  NpzReader(const NpzReader&) = delete;
  NpzReader& operator=(const NpzReader&) = delete;

  const std::filesystem::path& Path() const;
  // Keys (member names without ".npy") in archive order. Members not ending in ".npy" are
  // not arrays and are not listed.
  std::vector<std::string> Keys() const;
  bool Has(const std::string& key) const;
  // Decompresses and parses one member. Throws FormatError "FILE: lacks key 'k'" when absent.
  // Safe to call from several threads (calls are serialised internally).
  NpyArray Read(const std::string& key) const;
  // Read, then require a numeric dtype and a shape matching `pattern` (see npy.h).
  NpyArray ReadExpect(const std::string& key, const ShapePattern& pattern) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes an .npz archive atomically: one "<key>.npy" member per array, deflated when
// `compress` (np.savez_compressed) or stored (np.savez). Keys must be non-empty and unique
// (InvalidArgument otherwise).
void WriteNpz(const std::filesystem::path& path,
              const std::vector<std::pair<std::string, NpyArray>>& arrays,
              bool compress);

}  // namespace lt3d
