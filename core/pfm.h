// Portable float maps (.pfm), as used by FlyingThings3D for disparity and optical flow.
//
// Format: a line "PF" (3 channels) or "Pf" (1 channel), optionally followed by spaces; a line
// "W H"; a line holding the scale, whose sign gives the byte order (negative = little-endian,
// positive = big-endian); then W*H*channels float32 values with rows stored bottom-to-top.
// Readers return rows top-to-bottom (row 0 = the image's top row) in native byte order.
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace lt3d {

// Parses the bytes of a PFM file into CV_32FC1 ("Pf") or CV_32FC3 ("PF"). Throws FormatError
// starting with `name_for_errors` on a bad header or truncated data.
cv::Mat ParsePfm(const std::string& bytes, const std::string& name_for_errors);
cv::Mat ReadPfm(const std::filesystem::path& path);

// The bytes of a PFM file holding `image` (CV_32FC1 or CV_32FC3; InvalidArgument otherwise).
std::string SerializePfm(const cv::Mat& image, bool little_endian = true);
// Writes a PFM file atomically.
void WritePfm(const std::filesystem::path& path, const cv::Mat& image, bool little_endian = true);

}  // namespace lt3d
