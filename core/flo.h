// Middlebury optical flow files (.flo): the float32 magic 202021.25 ("PIEH" in little-endian
// bytes), int32 width, int32 height, then height*width (u, v) float32 pairs in row-major order,
// all little-endian. Flow is returned as CV_32FC2 with channel 0 = u (along x / columns) and
// channel 1 = v (along y / rows), in pixels.
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace lt3d {

// Parses the bytes of a .flo file. Throws FormatError starting with `name_for_errors` on a bad
// magic, non-positive or implausible size, or a length that differs from the header's.
cv::Mat ParseFlo(const std::string& bytes, const std::string& name_for_errors);
cv::Mat ReadFlo(const std::filesystem::path& path);

// The bytes of a .flo file holding `flow` (CV_32FC2; InvalidArgument otherwise).
std::string SerializeFlo(const cv::Mat& flow);
// Writes a .flo file atomically.
void WriteFlo(const std::filesystem::path& path, const cv::Mat& flow);

}  // namespace lt3d
