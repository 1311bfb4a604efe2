#include "core/npy.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

// Builds a .npy file by hand: magic, version, little-endian header length, header text, data.
std::string HandNpy(int major, const std::string& header, const std::string& data) {
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  size_t n = header.size();
  size_t length_bytes = major == 1 ? 2 : 4;
  for (size_t i = 0; i < length_bytes; ++i) out += static_cast<char>((n >> (8 * i)) & 0xFF);
  return out + header + data;
}

template <typename T>
std::string RawBytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// Message of the FormatError that `fn` throws; fails the test if it throws nothing else.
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

// Independent reference for binary16: (-1)^s * 2^(e-15) * (1 + m/1024), subnormal 2^-14 * m/1024.
double ReferenceHalf(uint16_t h) {
  int s = h >> 15;
  int e = (h >> 10) & 31;
  int m = h & 1023;
  double sign = s ? -1.0 : 1.0;
  if (e == 0) return sign * std::ldexp(m / 1024.0, -14);
  if (e == 31) return m == 0 ? sign * std::numeric_limits<double>::infinity() : std::nan("");
  return sign * std::ldexp(1.0 + m / 1024.0, e - 15);
}

uint32_t Bits(float f) {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

TEST_CASE("npy_half_to_float_all_bit_patterns") {
  for (uint32_t h = 0; h < 65536; ++h) {
    float f = HalfToFloat(static_cast<uint16_t>(h));
    double ref = ReferenceHalf(static_cast<uint16_t>(h));
    if (std::isnan(ref)) {
      REQUIRE(std::isnan(f));
      // The payload and sign survive: the top 10 mantissa bits are the half's mantissa.
      REQUIRE(((Bits(f) >> 13) & 0x3FF) == (h & 0x3FF));
      REQUIRE((Bits(f) >> 31) == (h >> 15));
    } else {
      REQUIRE(static_cast<double>(f) == ref);
      REQUIRE(std::signbit(f) == ((h >> 15) != 0));
    }
  }
  CHECK(HalfToFloat(0x3C00) == 1.0f);
  CHECK(HalfToFloat(0xC000) == -2.0f);
  CHECK(HalfToFloat(0x7BFF) == 65504.0f);
  CHECK(HalfToFloat(0x0001) == std::ldexp(1.0f, -24));
  CHECK(HalfToFloat(0x03FF) == std::ldexp(1023.0f, -24));
  CHECK(HalfToFloat(0x0400) == std::ldexp(1.0f, -14));
  CHECK(std::isinf(HalfToFloat(0xFC00)));
}

TEST_CASE("npy_float_to_half_rounds_to_nearest_even") {
  // Every finite half and infinity round-trips exactly; every NaN stays NaN.
  for (uint32_t h = 0; h < 65536; ++h) {
    uint16_t half = static_cast<uint16_t>(h);
    float f = HalfToFloat(half);
    if (std::isnan(f)) {
      REQUIRE(std::isnan(HalfToFloat(FloatToHalf(f))));
    } else {
      REQUIRE(FloatToHalf(f) == half);
    }
  }
  // 1 + 2^-11 is halfway between 1 and 1 + 2^-10: ties go to the even mantissa (1.0).
  CHECK(FloatToHalf(1.0f + std::ldexp(1.0f, -11)) == 0x3C00);
  // 1 + 3 * 2^-11 is halfway between 1 + 2^-10 (odd) and 1 + 2^-9 (even).
  CHECK(FloatToHalf(1.0f + 3 * std::ldexp(1.0f, -11)) == 0x3C02);
  CHECK(FloatToHalf(1.0f + std::ldexp(1.0f, -11) + std::ldexp(1.0f, -20)) == 0x3C01);
  CHECK(FloatToHalf(65519.0f) == 0x7BFF);
  CHECK(FloatToHalf(65520.0f) == 0x7C00);
  CHECK(FloatToHalf(1e10f) == 0x7C00);
  CHECK(FloatToHalf(-1e10f) == 0xFC00);
  // Half the smallest subnormal ties to zero; a little more rounds up to it.
  CHECK(FloatToHalf(std::ldexp(1.0f, -25)) == 0x0000);
  CHECK(FloatToHalf(std::ldexp(1.5f, -25)) == 0x0001);
  CHECK(FloatToHalf(std::ldexp(1.0f, -30)) == 0x0000);
  CHECK(FloatToHalf(-0.0f) == 0x8000);
  // The largest subnormal plus half a step carries into the smallest normal.
  CHECK(FloatToHalf(std::ldexp(1023.5f, -24)) == 0x0400);
}

TEST_CASE("npy_round_trip_every_dtype") {
  auto dir = test::ScratchDir("npy_round_trip");
  std::vector<size_t> shape = {2, 3};
  std::vector<float> f = {0.5f, -1.25f, 3e7f, -0.0f, 1e-3f, 42.0f};
  std::vector<double> d = {1e300, -2.5, 0.1, 7.0, -8.0, 1e-300};
  std::vector<uint8_t> u8 = {0, 1, 127, 128, 200, 255};
  std::vector<uint16_t> u16 = {0, 1, 1000, 40000, 65535, 7};
  std::vector<int32_t> i32 = {-2147483647 - 1, -1, 0, 1, 2147483647, 99};
  std::vector<int64_t> i64 = {
      std::numeric_limits<int64_t>::min(), -1, 0, 1, std::numeric_limits<int64_t>::max(), 5};
  std::vector<uint8_t> b = {0, 3, 1, 0, 0, 9};
  std::vector<float> h = {0.5f, -1.25f, 65504.0f, 0.0f, 0.099975586f, 2048.0f};

  struct Case {
    NpyArray array;
    std::string descr;
  };
  std::vector<Case> cases = {
      {NpyArray::FromFloat(shape, f.data()), "<f4"},
      {NpyArray::FromDouble(shape, d.data()), "<f8"},
      {NpyArray::FromUInt8(shape, u8.data()), "|u1"},
      {NpyArray::FromUInt16(shape, u16.data()), "<u2"},
      {NpyArray::FromInt32(shape, i32.data()), "<i4"},
      {NpyArray::FromInt64(shape, i64.data()), "<i8"},
      {NpyArray::FromBool(shape, b.data()), "|b1"},
      {NpyArray::FromFloatAsHalf(shape, h.data()), "<f2"},
      {NpyArray::FromBytes({"ab", "", std::string("hello\0x", 7), std::string("z\0\0", 3)}), "|S7"},
  };
  for (const auto& c : cases) {
    INFO(c.descr);
    CHECK(c.array.DTypeName() == c.descr);
    std::string bytes = SerializeNpy(c.array);
    // numpy aligns the data to 64 bytes and ends the header with a newline.
    size_t header_len = static_cast<uint8_t>(bytes[8]) | (static_cast<uint8_t>(bytes[9]) << 8);
    CHECK((10 + header_len) % 64 == 0);
    CHECK(bytes[9 + header_len] == '\n');
    CHECK(bytes.find("'descr': '" + c.descr + "'") != std::string::npos);
    auto path = dir / "a.npy";
    WriteNpy(path, c.array);
    NpyArray back = ReadNpy(path);
    CHECK(back.dtype == c.array.dtype);
    CHECK(back.item_size == c.array.item_size);
    CHECK(back.shape == c.array.shape);
    CHECK(back.fortran_order == false);
    CHECK(back.data == c.array.data);
  }
  CHECK(cases[0].array.ToFloat() == f);
  CHECK(cases[1].array.ToDouble() == d);
  CHECK(cases[2].array.ToInt64() == std::vector<int64_t>(u8.begin(), u8.end()));
  CHECK(cases[3].array.ToInt64() == std::vector<int64_t>(u16.begin(), u16.end()));
  CHECK(cases[4].array.ToInt64() == std::vector<int64_t>(i32.begin(), i32.end()));
  CHECK(cases[5].array.ToInt64() == i64);
  CHECK(cases[6].array.ToBool() == std::vector<uint8_t>{0, 1, 1, 0, 0, 1});
  CHECK(cases[7].array.ToFloat() ==
        std::vector<float>{0.5f, -1.25f, 65504.0f, 0.0f, 0.099975586f, 2048.0f});
  CHECK(cases[8].array.BytesAt(0) == "ab");
  CHECK(cases[8].array.BytesAt(1) == "");
  // Only trailing zeros are padding; an interior zero is data.
  CHECK(cases[8].array.BytesAt(2) == std::string("hello\0x", 7));
  CHECK(cases[8].array.BytesAt(3) == "z");
  CHECK(cases[8].array.NumElements() == 4);
}

TEST_CASE("npy_parses_hand_written_headers") {
  std::vector<float> values = {1, 2, 3, 4, 5, 6};
  std::string data = RawBytes(values);

  SECTION("odd spacing, double quotes, no trailing comma") {
    NpyArray a = ParseNpy(
        HandNpy(1, "{ \"descr\":'<f4' ,'fortran_order' :False,'shape':( 2 ,3 )}   \n", data),
        "x.npy");
    CHECK(a.shape == std::vector<size_t>{2, 3});
    CHECK(a.ToFloat() == values);
  }
  SECTION("keys in another order, python 2 long suffix") {
    NpyArray a = ParseNpy(
        HandNpy(1, "{'shape': (6L,), 'fortran_order': False, 'descr': '<f4'}\n", data), "x.npy");
    CHECK(a.shape == std::vector<size_t>{6});
    CHECK(a.DescribeShape() == "(6,)");
  }
  SECTION("version 2.0 header") {
    NpyArray a = ParseNpy(
        HandNpy(2, "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 2), }\n", data), "x.npy");
    CHECK(a.shape == std::vector<size_t>{3, 2});
    CHECK(a.ToFloat() == values);
  }
  SECTION("version 3.0 header") {
    NpyArray a = ParseNpy(
        HandNpy(3, "{'descr': '<f4', 'fortran_order': False, 'shape': (6,), }\n", data), "x.npy");
    CHECK(a.ToFloat() == values);
  }
  SECTION("0-d array") {
    NpyArray a = ParseNpy(
        HandNpy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (), }\n", data.substr(0, 4)),
        "x.npy");
    CHECK(a.shape.empty());
    CHECK(a.NumElements() == 1);
    CHECK(a.DescribeShape() == "()");
    CHECK(a.ToDouble() == std::vector<double>{1.0});
  }
  SECTION("empty array") {
    NpyArray a = ParseNpy(
        HandNpy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }\n", ""), "x.npy");
    CHECK(a.NumElements() == 0);
    CHECK(a.ToFloat().empty());
  }
}

TEST_CASE("npy_fortran_order_reads_in_c_order") {
  // The C-order array [[0, 1, 2], [3, 4, 5]] stored column-major is 0 3 1 4 2 5.
  std::vector<int32_t> stored = {0, 3, 1, 4, 2, 5};
  NpyArray a = ParseNpy(
      HandNpy(1, "{'descr': '<i4', 'fortran_order': True, 'shape': (2, 3), }\n", RawBytes(stored)),
      "f.npy");
  CHECK(a.fortran_order);
  CHECK(a.ToInt64() == std::vector<int64_t>{0, 1, 2, 3, 4, 5});
  CHECK(a.ToDouble() == std::vector<double>{0, 1, 2, 3, 4, 5});
  NpyArray c = a.ToCOrder();
  CHECK_FALSE(c.fortran_order);
  CHECK(c.data == NpyArray::FromInt32({2, 3}, std::vector<int32_t>{0, 1, 2, 3, 4, 5}.data()).data);

  // 3-d: element (i, j, k) of shape (2, 3, 4) holds 100i + 10j + k; Fortran storage puts i fastest.
  std::vector<double> fortran(24);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 4; ++k) fortran[i + 2 * (j + 3 * k)] = 100 * i + 10 * j + k;
    }
  }
  NpyArray b = ParseNpy(
      HandNpy(
          1, "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3, 4), }\n", RawBytes(fortran)),
      "f.npy");
  std::vector<double> c_order = b.ToDouble();
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 4; ++k) REQUIRE(c_order[(i * 3 + j) * 4 + k] == 100 * i + 10 * j + k);
    }
  }
  // Writing keeps the order flag, so the round trip is exact.
  NpyArray again = ParseNpy(SerializeNpy(b), "again.npy");
  CHECK(again.fortran_order);
  CHECK(again.ToDouble() == c_order);

  // Bytes arrays index in C order too.
  std::string strings = std::string("a\0b\0c\0d\0", 8);  // stored (0,0) (1,0) (0,1) (1,1)
  NpyArray s = ParseNpy(
      HandNpy(1, "{'descr': '|S2', 'fortran_order': True, 'shape': (2, 2), }\n", strings), "s.npy");
  CHECK(s.BytesAt(0) == "a");
  CHECK(s.BytesAt(1) == "c");
  CHECK(s.BytesAt(2) == "b");
  CHECK(s.BytesAt(3) == "d");
}

TEST_CASE("npy_big_endian_and_other_descrs") {
  // 1.5f is 0x3FC00000, -2.0 as double is 0xC000000000000000.
  NpyArray f = ParseNpy(HandNpy(1,
                                "{'descr': '>f4', 'fortran_order': False, 'shape': (1,), }\n",
                                std::string("\x3F\xC0\x00\x00", 4)),
                        "be.npy");
  CHECK(f.ToFloat() == std::vector<float>{1.5f});
  CHECK(f.DTypeName() == "<f4");
  NpyArray d = ParseNpy(HandNpy(1,
                                "{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }\n",
                                std::string("\xC0\x00\x00\x00\x00\x00\x00\x00", 8)),
                        "be.npy");
  CHECK(d.ToDouble() == std::vector<double>{-2.0});
  NpyArray i = ParseNpy(HandNpy(1,
                                "{'descr': '>i2', 'fortran_order': False, 'shape': (2,), }\n",
                                std::string("\xFF\xFE\x01\x00", 4)),
                        "be.npy");
  CHECK(i.ToInt64() == std::vector<int64_t>{-2, 256});
  NpyArray h = ParseNpy(HandNpy(1,
                                "{'descr': '>f2', 'fortran_order': False, 'shape': (1,), }\n",
                                std::string("\x3C\x00", 2)),
                        "be.npy");
  CHECK(h.ToFloat() == std::vector<float>{1.0f});
  NpyArray u = ParseNpy(HandNpy(1,
                                "{'descr': '<u8', 'fortran_order': False, 'shape': (1,), }\n",
                                std::string("\xFF\xFF\xFF\xFF\xFF\xFF\xFF\xFF", 8)),
                        "u.npy");
  CHECK(u.ToDouble() == std::vector<double>{18446744073709551615.0});
  CHECK(FormatErrorOf([&] { u.ToInt64(); }).find("int64 range") != std::string::npos);
  NpyArray i8 = ParseNpy(HandNpy(1,
                                 "{'descr': '|i1', 'fortran_order': False, 'shape': (2,), }\n",
                                 std::string("\x80\x7F", 2)),
                         "i.npy");
  CHECK(i8.ToInt64() == std::vector<int64_t>{-128, 127});
  NpyArray u4 = ParseNpy(HandNpy(1,
                                 "{'descr': '=u4', 'fortran_order': False, 'shape': (1,), }\n",
                                 std::string("\x01\x00\x00\x80", 4)),
                         "u.npy");
  CHECK(u4.ToInt64() == std::vector<int64_t>{2147483649});
}

TEST_CASE("npy_conversion_edge_cases") {
  std::vector<float> f = {1.9f, -1.9f, std::nanf(""), 0.0f};
  NpyArray a = NpyArray::FromFloat({4}, f.data());
  std::vector<uint8_t> truth = a.ToBool();
  CHECK(truth == std::vector<uint8_t>{1, 1, 1, 0});
  std::string message = FormatErrorOf([&] { a.ToInt64(); });
  CHECK(message.find("element 2") != std::string::npos);
  std::vector<float> g = {1.9f, -1.9f};
  CHECK(NpyArray::FromFloat({2}, g.data()).ToInt64() == std::vector<int64_t>{1, -1});
  NpyArray s = NpyArray::FromBytes({"x"});
  CHECK(FormatErrorOf([&] { s.ToFloat(); }).find("numeric") != std::string::npos);
  CHECK_THROWS_AS(s.BytesAt(1), InvalidArgument);
  CHECK_THROWS_AS(a.BytesAt(0), InvalidArgument);
}

TEST_CASE("npy_shape_checks") {
  std::vector<float> v(12);
  NpyArray a = NpyArray::FromFloat({2, 3, 2}, v.data());
  CHECK(ShapeMatches(a, {-1, -1, 2}));
  CHECK(ShapeMatches(a, {2, 3, 2}));
  CHECK_FALSE(ShapeMatches(a, {-1, 2}));
  CHECK_FALSE(ShapeMatches(a, {-1, -1, 3}));
  CHECK(DescribeShapePattern({-1, -1, 2}) == "(*, *, 2)");
  CHECK(DescribeShapePattern({4}) == "(4,)");
  CHECK(FormatErrorOf([&] {
          ExpectShape(a, {-1, -1, 3}, "anno.npz: key 'trajs_2d'");
        }) == "anno.npz: key 'trajs_2d': shape (2, 3, 2) (expected (*, *, 3))");
  CHECK_NOTHROW(ExpectShape(a, {-1, 3, -1}, "x"));
  CHECK_NOTHROW(ExpectNumeric(a, "x"));
  CHECK(FormatErrorOf([&] { ExpectNumeric(NpyArray::FromBytes({"ab"}), "v.npz: key 'k'"); }) ==
        "v.npz: key 'k': dtype |S2 (expected a numeric dtype)");
}

TEST_CASE("npy_rejects_corrupt_input") {
  const std::string good_header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }\n";
  const std::string data(24, '\0');
  auto error_of = [](const std::string& bytes) {
    return FormatErrorOf([&] { ParseNpy(bytes, "bad.npy"); });
  };
  auto header_error = [&](const std::string& header, const std::string& body) {
    return error_of(HandNpy(1, header, body));
  };

  CHECK(error_of("").find("bad.npy: not an npy file") == 0);
  CHECK(error_of("PK\x03\x04 not npy").find("magic") != std::string::npos);
  CHECK(error_of(std::string("\x93NUMPY", 6)).find("bad.npy") == 0);
  CHECK(error_of(std::string("\x93NUMPY\x04\x00", 8) + "xx").find("version 4.0") !=
        std::string::npos);
  CHECK(error_of(std::string("\x93NUMPY\x01\x00", 8)).find("truncated") != std::string::npos);
  CHECK(error_of(std::string("\x93NUMPY\x02\x00\x10\x00", 10)).find("truncated") !=
        std::string::npos);
  // Header length beyond the end of the file.
  CHECK(error_of(std::string("\x93NUMPY\x01\x00\xFF\x7F{}", 12)).find("runs past the end") !=
        std::string::npos);

  CHECK(header_error(good_header, data.substr(0, 23)).find("bad.npy: truncated npy data") == 0);
  CHECK(header_error(good_header, data + "x").find("after the array") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False}\n", data) ==
        "bad.npy: npy header lacks 'shape' (expected a tuple)");
  CHECK(header_error("{'fortran_order': False, 'shape': (6,)}\n", data) ==
        "bad.npy: npy header lacks 'descr' (expected a dtype string)");
  CHECK(header_error("{'descr': '<f4', 'shape': (6,)}\n", data).find("lacks 'fortran_order'") !=
        std::string::npos);
  CHECK(header_error("{'descr': '<U4', 'fortran_order': False, 'shape': (6,)}\n", data)
            .find("unsupported dtype '<U4'") != std::string::npos);
  CHECK(header_error("{'descr': '<f3', 'fortran_order': False, 'shape': (6,)}\n", data)
            .find("unsupported dtype") != std::string::npos);
  CHECK(header_error("{'descr': '|S0', 'fortran_order': False, 'shape': (6,)}\n", data)
            .find("unsupported dtype") != std::string::npos);
  CHECK(header_error("{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (6,)}\n", data)
            .find("structured dtypes") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': 0, 'shape': (6,)}\n", data)
            .find("malformed") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': 6}\n", data)
            .find("malformed") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (6)}\n", data)
            .find("parenthesised integer") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (-6,)}\n", data)
            .find("malformed") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), 'x': 1}\n", data)
            .find("malformed") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), 'x': 'y'}\n", data)
            .find("unexpected key 'x'") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2, 3)}\n",
                     data)
            .find("appears twice") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3)", data)
            .find("malformed") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3)} junk", data)
            .find("after the closing") != std::string::npos);
  CHECK(header_error("{'descr: '<f4', 'fortran_order': False, 'shape': (2, 3)}", data)
            .find("malformed") != std::string::npos);
  CHECK(header_error("{'descr': 'f4', 'fortran_order': False, 'shape': (2, 3)}", data)
            .find("unsupported dtype") != std::string::npos);
  CHECK(header_error("{'descr': 'f4\\x', 'fortran_order': False, 'shape': (2, 3)}", data)
            .find("escape") != std::string::npos);
  CHECK(header_error("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999,)}",
                     data)
            .find("too large") != std::string::npos);
  CHECK(header_error("{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296)}",
                     data)
            .find("too large") != std::string::npos);
  CHECK(header_error("", data).find("malformed") != std::string::npos);

  // Every truncation of a valid file fails cleanly with the file's name.
  std::string valid = HandNpy(1, good_header, data);
  for (size_t n = 0; n < valid.size(); ++n) {
    REQUIRE(FormatErrorOf([&] { ParseNpy(valid.substr(0, n), "cut.npy"); }).find("cut.npy: ") == 0);
  }
  // Every single-byte corruption of the header either parses or fails with a FormatError.
  for (size_t pos = 0; pos < 10 + good_header.size(); ++pos) {
    for (int value : {0, 32, 40, 41, 39, 44, 57, 255}) {
      std::string corrupt = valid;
      corrupt[pos] = static_cast<char>(value);
      try {
        NpyArray a = ParseNpy(corrupt, "c.npy");
        REQUIRE(a.data.size() == a.NumElements() * a.item_size);
      } catch (const FormatError& e) {
        REQUIRE(std::string(e.what()).find("c.npy: ") == 0);
      }
    }
  }
}

// Written by numpy 1.24: np.save(f, np.asfortranarray(np.arange(6, dtype='>i2').reshape(3, 2))).
const unsigned char kNumpyBigEndianFortran[] = {
    0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59, 0x01, 0x00, 0x76, 0x00, 0x7b, 0x27, 0x64, 0x65, 0x73, 0x63,
    0x72, 0x27, 0x3a, 0x20, 0x27, 0x3e, 0x69, 0x32, 0x27, 0x2c, 0x20, 0x27, 0x66, 0x6f, 0x72, 0x74,
    0x72, 0x61, 0x6e, 0x5f, 0x6f, 0x72, 0x64, 0x65, 0x72, 0x27, 0x3a, 0x20, 0x54, 0x72, 0x75, 0x65,
    0x2c, 0x20, 0x27, 0x73, 0x68, 0x61, 0x70, 0x65, 0x27, 0x3a, 0x20, 0x28, 0x33, 0x2c, 0x20, 0x32,
    0x29, 0x2c, 0x20, 0x7d, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20,
    0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20,
    0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20,
    0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x20, 0x0a,
    0x00, 0x00, 0x00, 0x02, 0x00, 0x04, 0x00, 0x01, 0x00, 0x03, 0x00, 0x05,
};

TEST_CASE("npy_reads_numpy_written_big_endian_fortran") {
  std::string bytes(reinterpret_cast<const char*>(kNumpyBigEndianFortran),
                    sizeof(kNumpyBigEndianFortran));
  NpyArray a = ParseNpy(bytes, "numpy.npy");
  CHECK(a.dtype == DType::kInt16);
  CHECK(a.fortran_order);
  CHECK(a.shape == std::vector<size_t>{3, 2});
  CHECK(a.ToInt64() == std::vector<int64_t>{0, 1, 2, 3, 4, 5});
}

TEST_CASE("npy_missing_file_is_io_error") {
  auto dir = test::ScratchDir("npy_missing");
  CHECK_THROWS_AS(ReadNpy(dir / "nope.npy"), IoError);
}

TEST_CASE("npy_long_shape_header") {
  // A 20-d shape still fits a version 1.0 header.
  std::vector<size_t> shape(20, 1);
  std::vector<uint8_t> one = {7};
  NpyArray a = NpyArray::FromUInt8(shape, one.data());
  std::string bytes = SerializeNpy(a);
  CHECK(bytes[6] == 1);
  NpyArray back = ParseNpy(bytes, "long.npy");
  CHECK(back.shape == shape);
  CHECK(back.ToInt64() == std::vector<int64_t>{7});
}

}  // namespace
}  // namespace lt3d
