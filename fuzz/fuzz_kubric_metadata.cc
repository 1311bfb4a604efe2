// Fuzzes ParseKubricMetadata (Kubric metadata.json: camera, instances, poses).
#include <cstdint>
#include <string>

#include "fuzz/fuzz_util.h"
#include "loaders/kubric.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] { lt3d::ParseKubricMetadata(text, "metadata.json"); });
  return 0;
}
