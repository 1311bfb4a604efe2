#include "core/flo.h"

#include <cstring>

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

std::string Header(int32_t w, int32_t h) {
  std::string out = "PIEH";
  out.append(reinterpret_cast<const char*>(&w), 4);
  out.append(reinterpret_cast<const char*>(&h), 4);
  return out;
}

TEST_CASE("flo_round_trip") {
  auto dir = test::ScratchDir("flo_round_trip");
  cv::Mat flow(3, 4, CV_32FC2);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) flow.at<cv::Vec2f>(r, c) = cv::Vec2f(c + 0.5f, -r - 0.25f);
  }
  flow.at<cv::Vec2f>(2, 3)[0] = 1e9f;  // "unknown flow" marker used by Middlebury
  auto path = dir / "f.flo";
  WriteFlo(path, flow);
  std::string bytes = ReadFileBytes(path);
  REQUIRE(bytes.size() == 12 + 3 * 4 * 8);
  float magic;
  std::memcpy(&magic, bytes.data(), 4);
  CHECK(magic == 202021.25f);
  CHECK(bytes.compare(0, 12, Header(4, 3)) == 0);
  // Row-major (u, v) pairs: the second float is v of pixel (0, 0); the 9th is u of pixel (1, 0).
  float v00;
  float u10;
  std::memcpy(&v00, bytes.data() + 12 + 4, 4);
  std::memcpy(&u10, bytes.data() + 12 + 8 * 4, 4);
  CHECK(v00 == -0.25f);
  CHECK(u10 == 0.5f);
  cv::Mat back = ReadFlo(path);
  REQUIRE(back.type() == CV_32FC2);
  REQUIRE(back.size() == flow.size());
  for (int r = 0; r < 3; ++r) CHECK(std::memcmp(back.ptr(r), flow.ptr(r), 4 * 8) == 0);
  CHECK_THROWS_AS(SerializeFlo(cv::Mat(2, 2, CV_32FC3)), InvalidArgument);
  CHECK_THROWS_AS(SerializeFlo(cv::Mat()), InvalidArgument);
}

TEST_CASE("flo_rejects_corrupt_input") {
  std::string data(2 * 3 * 8, '\0');
  auto error_of = [](const std::string& bytes) {
    return FormatErrorOf([&] { ParseFlo(bytes, "bad.flo"); });
  };
  CHECK(error_of("").find("bad.flo: not a .flo file") == 0);
  CHECK(error_of("PIEG" + Header(3, 2).substr(4) + data).find("magic") != std::string::npos);
  CHECK(error_of("PIEH\x03").find("truncated .flo header") != std::string::npos);
  CHECK(error_of(Header(0, 2) + data).find(".flo size 0x2") != std::string::npos);
  CHECK(error_of(Header(3, -2) + data).find(".flo size 3x-2") != std::string::npos);
  CHECK(error_of(Header(100000, 2) + data).find("expected 1..99999") != std::string::npos);
  CHECK(error_of(Header(3, 2) + data.substr(1)) ==
        "bad.flo: .flo data of 47 bytes (expected 48 for 3x2 flow)");
  CHECK(error_of(Header(3, 2) + data + "xx").find("data of 50 bytes") != std::string::npos);
  // The largest legal header with no data must not allocate before checking the length.
  CHECK(error_of(Header(99999, 99999)).find("data of 0 bytes") != std::string::npos);
  auto dir = test::ScratchDir("flo_bad");
  CHECK_THROWS_AS(ReadFlo(dir / "missing.flo"), IoError);
  std::string good = Header(3, 2) + data;
  for (size_t n = 0; n < good.size(); ++n) {
    REQUIRE(FormatErrorOf([&] { ParseFlo(good.substr(0, n), "cut.flo"); }).find("cut.flo: ") == 0);
  }
}

}  // namespace
}  // namespace lt3d
