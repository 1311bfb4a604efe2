#include "core/pfm.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

template <typename Fn>
std::string FormatErrorOf(Fn&& fn) {
  try {
    fn();
  } catch (const FormatError& e) {
    return e.what();
  }
  FAIL("expected a FormatError");
  return "";
}

cv::Mat Pattern(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  int channels = m.channels();
  for (int r = 0; r < rows; ++r) {
    float* p = m.ptr<float>(r);
    for (int i = 0; i < cols * channels; ++i) p[i] = static_cast<float>(r * 1000 + i) - 0.25f;
  }
  return m;
}

// Bit-for-bit equality, row by row (views need not be continuous).
bool SameFloats(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

TEST_CASE("pfm_reads_real_flyingthings_disparity") {
  auto path = test::SharedDir() / "data/real/flyingthings_like_raft3d/disp1.pfm";
  cv::Mat disp = ReadPfm(path);
  REQUIRE(disp.type() == CV_32FC1);
  REQUIRE(disp.cols == 960);
  REQUIRE(disp.rows == 540);
  double lo = 0;
  double hi = 0;
  REQUIRE(cv::checkRange(disp));
  cv::minMaxLoc(disp, &lo, &hi);
  // Measured on this file: min 1.1326, max 108.9174 px; disparities of a 960-px-wide stereo
  // pair at fx = 1050 are positive and well below the image width.
  CHECK(lo > 0);
  CHECK(hi < 960);
  CHECK(lo == Approx(1.1326).margin(1e-3));
  CHECK(hi == Approx(108.9174).margin(1e-3));

  // The header "Pf \n960 540 \n-1.0\n" is 18 bytes; the file's LAST stored row is the top row.
  std::ifstream in(path, std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(raw.compare(0, 18, "Pf \n960 540 \n-1.0\n") == 0);
  REQUIRE(raw.size() == 18 + 960 * 540 * 4);
  std::vector<float> last_stored(960);
  std::vector<float> first_stored(960);
  std::memcpy(last_stored.data(), raw.data() + 18 + 539 * 960 * 4, 960 * 4);
  std::memcpy(first_stored.data(), raw.data() + 18, 960 * 4);
  for (int x = 0; x < 960; ++x) {
    REQUIRE(disp.at<float>(0, x) == last_stored[x]);
    REQUIRE(disp.at<float>(539, x) == first_stored[x]);
  }
}

TEST_CASE("pfm_round_trip_both_byte_orders") {
  auto dir = test::ScratchDir("pfm_round_trip");
  for (int type : {CV_32FC1, CV_32FC3}) {
    for (bool little : {true, false}) {
      INFO("type " << type << " little " << little);
      cv::Mat image = Pattern(5, 7, type);
      image.at<float>(0, 0) = std::numeric_limits<float>::infinity();
      auto path = dir / "x.pfm";
      WritePfm(path, image, little);
      std::string bytes = ReadFileBytes(path);
      std::string header = std::string(type == CV_32FC3 ? "PF" : "Pf") + "\n7 5\n" +
                           (little ? "-1.0" : "1.0") + "\n";
      CHECK(bytes.compare(0, header.size(), header) == 0);
      // Bottom row first in the file.
      float first;
      std::memcpy(&first, bytes.data() + header.size(), 4);
      if (!little) {
        uint32_t u;
        std::memcpy(&u, &first, 4);
        u = __builtin_bswap32(u);
        std::memcpy(&first, &u, 4);
      }
      CHECK(first == image.ptr<float>(4)[0]);
      cv::Mat back = ReadPfm(path);
      CHECK(SameFloats(back, image));
    }
  }
  // A non-continuous view (a column slice) is written correctly.
  cv::Mat big = Pattern(6, 10, CV_32FC1);
  cv::Mat view = big.colRange(2, 5);
  CHECK(SameFloats(ParsePfm(SerializePfm(view), "view.pfm"), view.clone()));
  CHECK_THROWS_AS(SerializePfm(cv::Mat(2, 2, CV_8UC1)), InvalidArgument);
  CHECK_THROWS_AS(SerializePfm(cv::Mat(2, 2, CV_32FC2)), InvalidArgument);
}

TEST_CASE("pfm_tolerates_header_spacing") {
  std::string data(2 * 3 * 4, '\0');
  float v = 2.5f;
  std::memcpy(data.data(), &v, 4);  // bottom-left pixel
  cv::Mat m = ParsePfm("Pf  \r\n3  2\t\n-0.5 \n" + data, "sp.pfm");
  CHECK(m.rows == 2);
  CHECK(m.cols == 3);
  CHECK(m.at<float>(1, 0) == 2.5f);
}

TEST_CASE("pfm_rejects_corrupt_input") {
  std::string data(2 * 3 * 4, '\0');
  auto error_of = [](const std::string& bytes) {
    return FormatErrorOf([&] { ParsePfm(bytes, "bad.pfm"); });
  };
  CHECK(error_of("").find("bad.pfm: truncated PFM header") == 0);
  CHECK(error_of("P6\n3 2\n255\n" + data) ==
        "bad.pfm: not a PFM file (expected the first line 'PF' or 'Pf')");
  CHECK(error_of("Pf\n3\n-1\n" + data).find("size line '3'") != std::string::npos);
  CHECK(error_of("Pf\n3 x\n-1\n" + data).find("expected two positive integers") !=
        std::string::npos);
  CHECK(error_of("Pf\n0 2\n-1\n" + data).find("expected two positive integers") !=
        std::string::npos);
  CHECK(error_of("Pf\n-3 2\n-1\n" + data).find("expected two positive integers") !=
        std::string::npos);
  CHECK(error_of("Pf\n99999999 99999999\n-1\n" + data).find("expected two positive integers") !=
        std::string::npos);
  CHECK(error_of("Pf\n3 2\n0\n" + data).find("scale line '0'") != std::string::npos);
  CHECK(error_of("Pf\n3 2\nabc\n" + data).find("scale line 'abc'") != std::string::npos);
  CHECK(error_of("Pf\n3 2\nnan\n" + data).find("scale line") != std::string::npos);
  CHECK(error_of("Pf\n3 2\n-1\n" + data.substr(1))
            .find("bad.pfm: PFM data of 23 bytes (expected 24") == 0);
  CHECK(error_of("PF\n3 2\n-1\n" + data).find("3 channel(s)") != std::string::npos);
  CHECK(error_of("Pf\n3 2\n-1\n" + data + "x").find("PFM data of 25 bytes") != std::string::npos);
  CHECK(error_of(std::string(1000, 'P')).find("truncated PFM header") != std::string::npos);

  auto dir = test::ScratchDir("pfm_bad");
  CHECK_THROWS_AS(ReadPfm(dir / "missing.pfm"), IoError);
  std::string good = "Pf\n3 2\n-1\n" + data;
  for (size_t n = 0; n < good.size(); ++n) {
    REQUIRE(FormatErrorOf([&] { ParsePfm(good.substr(0, n), "cut.pfm"); }).find("cut.pfm: ") == 0);
  }
}

}  // namespace
}  // namespace lt3d
