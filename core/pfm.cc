#include "core/pfm.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lt3d {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "lt3d assumes a little-endian host");

constexpr int kMaxSide = 1 << 20;

std::string Trim(const std::string& s) {
  size_t begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  size_t end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

// Returns the next '\n'-terminated line starting at *pos and moves *pos past it.
std::string NextLine(const std::string& bytes,
                     size_t* pos,
                     const std::string& name,
                     const char* what) {
  // Header lines are short; bounding the search keeps a binary file from being scanned whole.
  size_t limit = std::min(bytes.size(), *pos + 256);
  auto newline = std::find(bytes.begin() + static_cast<std::ptrdiff_t>(*pos),
                           bytes.begin() + static_cast<std::ptrdiff_t>(limit),
                           '\n');
  size_t end = static_cast<size_t>(newline - bytes.begin());
  LT3D_CHECK_INPUT(end < limit,
                   FormatError,
                   "{}: truncated PFM header (expected {} on its own line)",
                   name,
                   what);
  std::string line = bytes.substr(*pos, end - *pos);
  *pos = end + 1;
  return line;
}

bool ParseSide(const std::string& token, int* value) {
  if (token.empty() || token.size() > 7 ||
      !std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  *value = std::atoi(token.c_str());
  return *value > 0 && *value <= kMaxSide;
}

}  // namespace

cv::Mat ParsePfm(const std::string& bytes, const std::string& name) {
  size_t pos = 0;
  std::string magic = Trim(NextLine(bytes, &pos, name, "'PF' or 'Pf'"));
  LT3D_CHECK_INPUT(magic == "PF" || magic == "Pf",
                   FormatError,
                   "{}: not a PFM file (expected the first line 'PF' or 'Pf')",
                   name);
  int channels = magic == "PF" ? 3 : 1;

  std::string size_line = Trim(NextLine(bytes, &pos, name, "'W H'"));
  size_t space = size_line.find_first_of(" \t");
  int width = 0;
  int height = 0;
  LT3D_CHECK_INPUT(space != std::string::npos && ParseSide(size_line.substr(0, space), &width) &&
                       ParseSide(Trim(size_line.substr(space)), &height),
                   FormatError,
                   "{}: PFM size line '{}' (expected two positive integers 'W H')",
                   name,
                   size_line);

  std::string scale_line = Trim(NextLine(bytes, &pos, name, "the scale"));
  char* end = nullptr;
  double scale = scale_line.empty() ? 0.0 : std::strtod(scale_line.c_str(), &end);
  LT3D_CHECK_INPUT(!scale_line.empty() && end == scale_line.c_str() + scale_line.size() &&
                       std::isfinite(scale) && scale != 0.0,
                   FormatError,
                   "{}: PFM scale line '{}' (expected a non-zero number; negative = little-endian)",
                   name,
                   scale_line);
  bool little_endian = scale < 0;

  size_t row_floats = static_cast<size_t>(width) * static_cast<size_t>(channels);
  size_t expected = row_floats * static_cast<size_t>(height) * sizeof(float);
  size_t available = bytes.size() - pos;
  LT3D_CHECK_INPUT(available == expected,
                   FormatError,
                   "{}: PFM data of {} bytes (expected {} for {}x{} with {} channel(s))",
                   name,
                   available,
                   expected,
                   width,
                   height,
                   channels);

  cv::Mat image(height, width, channels == 3 ? CV_32FC3 : CV_32FC1);
  size_t row_bytes = row_floats * sizeof(float);
  for (int r = 0; r < height; ++r) {
    // File rows run bottom-to-top.
    const char* src = bytes.data() + pos + static_cast<size_t>(height - 1 - r) * row_bytes;
    uint8_t* dst = image.ptr<uint8_t>(r);
    std::memcpy(dst, src, row_bytes);
    if (!little_endian) {
      for (size_t i = 0; i < row_bytes; i += 4) std::reverse(dst + i, dst + i + 4);
    }
  }
  return image;
}

cv::Mat ReadPfm(const std::filesystem::path& path) {
  return ParsePfm(ReadFileBytes(path), path.string());
}

std::string SerializePfm(const cv::Mat& image, bool little_endian) {
  LT3D_CHECK_INPUT(image.type() == CV_32FC1 || image.type() == CV_32FC3,
                   InvalidArgument,
                   "PFM images must be CV_32FC1 or CV_32FC3 (got OpenCV type {})",
                   image.type());
  LT3D_CHECK_INPUT(!image.empty(), InvalidArgument, "PFM images must not be empty");
  std::string out = fmt::format("{}\n{} {}\n{}\n",
                                image.channels() == 3 ? "PF" : "Pf",
                                image.cols,
                                image.rows,
                                little_endian ? "-1.0" : "1.0");
  size_t header = out.size();
  size_t row_bytes =
      static_cast<size_t>(image.cols) * static_cast<size_t>(image.channels()) * sizeof(float);
  out.resize(header + row_bytes * static_cast<size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) {
    char* dst = out.data() + header + static_cast<size_t>(image.rows - 1 - r) * row_bytes;
    std::memcpy(dst, image.ptr<uint8_t>(r), row_bytes);
    if (!little_endian) {
      for (size_t i = 0; i < row_bytes; i += 4) std::reverse(dst + i, dst + i + 4);
    }
  }
  return out;
}

void WritePfm(const std::filesystem::path& path, const cv::Mat& image, bool little_endian) {
  WriteFileAtomic(path, SerializePfm(image, little_endian));
}

}  // namespace lt3d
