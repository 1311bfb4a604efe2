#include "core/flo.h"

#include <cstdint>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lt3d {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "lt3d assumes a little-endian host");

constexpr float kMagic = 202021.25f;
constexpr size_t kHeaderSize = 12;
// The Middlebury reference code rejects larger sizes as corrupt.
constexpr int32_t kMaxSide = 99999;

}  // namespace

cv::Mat ParseFlo(const std::string& bytes, const std::string& name) {
  LT3D_CHECK_INPUT(bytes.size() >= 4 && bytes.compare(0, 4, "PIEH") == 0,
                   FormatError,
                   "{}: not a .flo file (expected the magic 'PIEH' = 202021.25f)",
                   name);
  LT3D_CHECK_INPUT(bytes.size() >= kHeaderSize,
                   FormatError,
                   "{}: truncated .flo header (expected 12 bytes)",
                   name);
  int32_t width = 0;
  int32_t height = 0;
  std::memcpy(&width, bytes.data() + 4, 4);
  std::memcpy(&height, bytes.data() + 8, 4);
  LT3D_CHECK_INPUT(width > 0 && height > 0 && width <= kMaxSide && height <= kMaxSide,
                   FormatError,
                   "{}: .flo size {}x{} (expected 1..{} for both width and height)",
                   name,
                   width,
                   height,
                   kMaxSide);
  size_t expected = static_cast<size_t>(width) * static_cast<size_t>(height) * 2 * sizeof(float);
  LT3D_CHECK_INPUT(bytes.size() - kHeaderSize == expected,
                   FormatError,
                   "{}: .flo data of {} bytes (expected {} for {}x{} flow)",
                   name,
                   bytes.size() - kHeaderSize,
                   expected,
                   width,
                   height);
  cv::Mat flow(height, width, CV_32FC2);
  size_t row_bytes = static_cast<size_t>(width) * 2 * sizeof(float);
  for (int r = 0; r < height; ++r) {
    std::memcpy(flow.ptr<uint8_t>(r),
                bytes.data() + kHeaderSize + static_cast<size_t>(r) * row_bytes,
                row_bytes);
  }
  return flow;
}

cv::Mat ReadFlo(const std::filesystem::path& path) {
  return ParseFlo(ReadFileBytes(path), path.string());
}

std::string SerializeFlo(const cv::Mat& flow) {
  LT3D_CHECK_INPUT(
      flow.type() == CV_32FC2 && !flow.empty() && flow.cols <= kMaxSide && flow.rows <= kMaxSide,
      InvalidArgument,
      ".flo flow must be a non-empty CV_32FC2 of at most {} pixels a side (got type {}, {}x{})",
      kMaxSide,
      flow.type(),
      flow.cols,
      flow.rows);
  size_t row_bytes = static_cast<size_t>(flow.cols) * 2 * sizeof(float);
  std::string out(kHeaderSize + row_bytes * static_cast<size_t>(flow.rows), '\0');
  int32_t width = flow.cols;
  int32_t height = flow.rows;
  std::memcpy(out.data(), &kMagic, 4);
  std::memcpy(out.data() + 4, &width, 4);
  std::memcpy(out.data() + 8, &height, 4);
  for (int r = 0; r < flow.rows; ++r) {
    std::memcpy(out.data() + kHeaderSize + static_cast<size_t>(r) * row_bytes,
                flow.ptr<uint8_t>(r),
                row_bytes);
  }
  return out;
}

void WriteFlo(const std::filesystem::path& path, const cv::Mat& flow) {
  WriteFileAtomic(path, SerializeFlo(flow));
}

}  // namespace lt3d
