// Fuzzes ParsePfm (1- and 3-channel, either byte order, bottom-up rows).
#include <cstdint>
#include <string>

#include "core/pfm.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] { lt3d::ParsePfm(bytes, "fuzz.pfm"); });
  return 0;
}
