// Fuzzes ReadPredictionHdf5 over a temp file (also the header check it starts with).
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/hdf5_io.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = lt3d::fuzz::WriteTempInput(data, size, ".h5");
  lt3d::IsLt3dHdf5(path);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] {
    std::string name;
    lt3d::ReadPredictionHdf5(path, &name);
  });
  return 0;
}
