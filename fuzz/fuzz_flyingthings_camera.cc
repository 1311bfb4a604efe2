// Fuzzes ParseFlyingThingsCameraData (camera_data.txt: "Frame", "L", "R" lines of 4x4 poses).
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "loaders/flyingthings.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] { lt3d::ParseFlyingThingsCameraData(text, "camera_data.txt"); });
  return 0;
}
