// Fuzzes LoadTapVid3dSequence over a temp .npz, and decodes the first frames (the JPEG bytes
// and the frame count come from the file).
#include <algorithm>
#include <cstdint>
#include <filesystem>

#include "fuzz/fuzz_util.h"
#include "loaders/tapvid3d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = lt3d::fuzz::WriteTempInput(data, size, "_tapvid3d.npz");
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] {
    const lt3d::Sequence seq = lt3d::LoadTapVid3dSequence(path);
    const int frames = std::min(seq.frames->NumFrames(), 2);
    for (int t = 0; t < frames; ++t) seq.frames->Load(t);
  });
  return 0;
}
