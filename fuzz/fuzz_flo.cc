// Fuzzes ParseFlo (Middlebury optical flow).
#include <cstdint>
#include <string>

#include "core/flo.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] { lt3d::ParseFlo(bytes, "fuzz.flo"); });
  return 0;
}
