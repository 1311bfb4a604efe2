// Fuzzes NpzReader: opening the archive, listing its keys and reading every member.
#include <cstdint>
#include <filesystem>

#include "core/npz.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = lt3d::fuzz::WriteTempInput(data, size, ".npz");
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] {
    const lt3d::NpzReader reader(path);
    for (const std::string& key : reader.Keys()) {
      lt3d::fuzz::ExpectOnlyLt3dErrors([&] { reader.ReadExpect(key, {-1, -1}); });
    }
  });
  return 0;
}
