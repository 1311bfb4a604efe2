#include "core/npz.h"

#include <sys/stat.h>
#include <zlib.h>

#include <fstream>
#include <thread>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

void Put16(std::string* s, uint32_t v) {
  s->push_back(static_cast<char>(v & 0xFF));
  s->push_back(static_cast<char>((v >> 8) & 0xFF));
}

void Put32(std::string* s, uint32_t v) {
  Put16(s, v & 0xFFFF);
  Put16(s, v >> 16);
}

void Put64(std::string* s, uint64_t v) {
  Put32(s, static_cast<uint32_t>(v));
  Put32(s, static_cast<uint32_t>(v >> 32));
}

std::string RawDeflate(const std::string& data) {
  z_stream z{};
  REQUIRE(deflateInit2(&z, Z_BEST_COMPRESSION, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::string out(deflateBound(&z, data.size()), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

struct Member {
  std::string name;
  std::string data;
  bool deflate = false;
  // What Python's zipfile writes for numpy (force_zip64=True): 0xFFFFFFFF sizes in the local
  // header and the real sizes in a zip64 extra field.
  bool zip64_local = false;
};

// A zip archive built byte by byte (independent of libzip's writer).
std::string HandZip(const std::vector<Member>& members) {
  std::string body;
  std::string central;
  for (const auto& m : members) {
    std::string payload = m.deflate ? RawDeflate(m.data) : m.data;
    uint32_t crc = static_cast<uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(m.data.data()), static_cast<uInt>(m.data.size())));
    uint32_t offset = static_cast<uint32_t>(body.size());
    std::string extra;
    if (m.zip64_local) {
      Put16(&extra, 1);
      Put16(&extra, 16);
      Put64(&extra, m.data.size());
      Put64(&extra, payload.size());
    }
    Put32(&body, 0x04034b50);
    Put16(&body, m.zip64_local ? 45 : 20);
    Put16(&body, 0);
    Put16(&body, m.deflate ? 8 : 0);
    Put16(&body, 0);
    Put16(&body, 0x21);
    Put32(&body, crc);
    Put32(&body, m.zip64_local ? 0xFFFFFFFFu : static_cast<uint32_t>(payload.size()));
    Put32(&body, m.zip64_local ? 0xFFFFFFFFu : static_cast<uint32_t>(m.data.size()));
    Put16(&body, static_cast<uint32_t>(m.name.size()));
    Put16(&body, static_cast<uint32_t>(extra.size()));
    body += m.name;
    body += extra;
    body += payload;

    Put32(&central, 0x02014b50);
    Put16(&central, 20);
    Put16(&central, m.zip64_local ? 45 : 20);
    Put16(&central, 0);
    Put16(&central, m.deflate ? 8 : 0);
    Put16(&central, 0);
    Put16(&central, 0x21);
    Put32(&central, crc);
    Put32(&central, static_cast<uint32_t>(payload.size()));
    Put32(&central, static_cast<uint32_t>(m.data.size()));
    Put16(&central, static_cast<uint32_t>(m.name.size()));
    Put16(&central, 0);
    Put16(&central, 0);
    Put16(&central, 0);
    Put16(&central, 0);
    Put32(&central, 0x01800000);
    Put32(&central, offset);
    central += m.name;
  }
  std::string out = body + central;
  Put32(&out, 0x06054b50);
  Put16(&out, 0);
  Put16(&out, 0);
  Put16(&out, static_cast<uint32_t>(members.size()));
  Put16(&out, static_cast<uint32_t>(members.size()));
  Put32(&out, static_cast<uint32_t>(central.size()));
  Put32(&out, static_cast<uint32_t>(body.size()));
  Put16(&out, 0);
  return out;
}

void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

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

NpyArray Ramp(std::vector<size_t> shape) {
  std::vector<float> v(1);
  size_t n = 1;
  for (size_t d : shape) n *= d;
  v.resize(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<float>(i) * 0.5f - 3.0f;
  return NpyArray::FromFloat(std::move(shape), v.data());
}

TEST_CASE("npz_round_trip_stored_and_deflated") {
  auto dir = test::ScratchDir("npz_round_trip");
  std::vector<uint8_t> vis = {1, 0, 1, 1, 0, 0};
  std::vector<float> tracks(300 * 4);
  for (size_t i = 0; i < tracks.size(); ++i) tracks[i] = static_cast<float>(i % 17);
  std::vector<std::pair<std::string, NpyArray>> arrays = {
      {"trajs_2d", Ramp({4, 5, 2})},
      {"visibs", NpyArray::FromBool({2, 3}, vis.data())},
      {"images_jpeg_bytes", NpyArray::FromBytes({"abc", "de"})},
      {"tracks", NpyArray::FromFloatAsHalf({300, 4}, tracks.data())},
  };
  for (bool compress : {false, true}) {
    INFO("compress " << compress);
    auto path = dir / (compress ? "c.npz" : "s.npz");
    WriteNpz(path, arrays, compress);
    NpzReader reader(path);
    CHECK(reader.Path() == path);
    CHECK(reader.Keys() ==
          std::vector<std::string>{"trajs_2d", "visibs", "images_jpeg_bytes", "tracks"});
    CHECK(reader.Has("visibs"));
    CHECK_FALSE(reader.Has("visibs.npy"));
    for (const auto& [key, array] : arrays) {
      NpyArray back = reader.Read(key);
      CHECK(back.dtype == array.dtype);
      CHECK(back.shape == array.shape);
      CHECK(back.data == array.data);
    }
    CHECK(reader.Read("tracks").ToFloat() == tracks);
    CHECK(reader.Read("images_jpeg_bytes").BytesAt(1) == "de");
    // The file is readable by others, like any file numpy writes (libzip's temp file is 0600).
    struct stat st;
    REQUIRE(::stat(path.c_str(), &st) == 0);
    CHECK((st.st_mode & S_IRGRP) != 0);
  }
  // Compression really happened: the repetitive float16 member shrinks.
  CHECK(std::filesystem::file_size(dir / "c.npz") < std::filesystem::file_size(dir / "s.npz"));
  // Nothing but the two archives is left in the folder.
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  CHECK(files == 2);
}

TEST_CASE("npz_empty_archive") {
  auto dir = test::ScratchDir("npz_empty");
  WriteNpz(dir / "e.npz", {}, true);
  NpzReader reader(dir / "e.npz");
  CHECK(reader.Keys().empty());
  CHECK(FormatErrorOf([&] { reader.Read("x"); }) == (dir / "e.npz").string() + ": lacks key 'x'");
}

TEST_CASE("npz_reads_hand_built_archives") {
  auto dir = test::ScratchDir("npz_hand");
  NpyArray a = Ramp({3, 7});
  NpyArray b = NpyArray::FromBytes({"x", "yy", "zzz"});
  std::string a_bytes = SerializeNpy(a);
  std::string b_bytes = SerializeNpy(b);
  auto path = dir / "hand.npz";
  WriteBytes(path,
             HandZip({{"a.npy", a_bytes, true, false},
                      {"b.npy", b_bytes, false, false},
                      {"c.npy", a_bytes, true, true},
                      {"d.npy", b_bytes, false, true},
                      {"notes.txt", "not an array", false, false}}));
  NpzReader reader(path);
  CHECK(reader.Keys() == std::vector<std::string>{"a", "b", "c", "d"});
  CHECK(reader.Read("a").data == a.data);
  CHECK(reader.Read("b").BytesAt(2) == "zzz");
  CHECK(reader.Read("c").ToFloat() == a.ToFloat());
  CHECK(reader.Read("d").BytesAt(0) == "x");
  CHECK(FormatErrorOf([&] { reader.Read("notes"); }).find("lacks key 'notes'") !=
        std::string::npos);
}

TEST_CASE("npz_read_expect_checks_dtype_and_shape") {
  auto dir = test::ScratchDir("npz_expect");
  auto path = dir / "anno.npz";
  WriteNpz(path, {{"trajs_2d", Ramp({4, 5, 2})}, {"names", NpyArray::FromBytes({"a"})}}, true);
  NpzReader reader(path);
  CHECK(reader.ReadExpect("trajs_2d", {-1, -1, 2}).shape == std::vector<size_t>{4, 5, 2});
  CHECK(FormatErrorOf([&] {
          reader.ReadExpect("trajs_2d", {-1, -1, 3});
        }) == path.string() + ": key 'trajs_2d': shape (4, 5, 2) (expected (*, *, 3))");
  CHECK(FormatErrorOf([&] { reader.ReadExpect("names", {-1}); }) ==
        path.string() + ": key 'names': dtype |S1 (expected a numeric dtype)");
  CHECK(FormatErrorOf([&] { reader.ReadExpect("missing", {-1}); }) ==
        path.string() + ": lacks key 'missing'");
}

TEST_CASE("npz_concurrent_reads") {
  auto dir = test::ScratchDir("npz_threads");
  auto path = dir / "t.npz";
  WriteNpz(path, {{"a", Ramp({100, 10})}, {"b", Ramp({7})}}, true);
  NpzReader reader(path);
  std::vector<std::thread> threads;
  threads.reserve(8);
  std::vector<int> ok(8, 0);
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        ok[t] += reader.Read(i % 2 ? "a" : "b").NumElements() == (i % 2 ? 1000u : 7u);
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int count : ok) CHECK(count == 20);
}

TEST_CASE("npz_rejects_bad_input") {
  auto dir = test::ScratchDir("npz_bad");
  CHECK_THROWS_AS(NpzReader(dir / "missing.npz"), IoError);
  CHECK_THROWS_AS(NpzReader(dir), IoError);

  WriteBytes(dir / "text.npz", "this is not a zip file at all, just text");
  CHECK(FormatErrorOf([&] {
          NpzReader r(dir / "text.npz");
        }).find((dir / "text.npz").string() + ": not a valid npz") == 0);

  // A member that is not an npy file names the archive and the key.
  WriteBytes(dir / "junk.npz", HandZip({{"k.npy", "garbage bytes", true, false}}));
  NpzReader junk(dir / "junk.npz");
  CHECK(FormatErrorOf([&] { junk.Read("k"); }) ==
        (dir / "junk.npz").string() + ": key 'k': not an npy file (expected the magic \\x93NUMPY)");

  CHECK_THROWS_AS(WriteNpz(dir / "dup.npz", {{"a", Ramp({1})}, {"a", Ramp({2})}}, false),
                  InvalidArgument);
  CHECK_THROWS_AS(WriteNpz(dir / "empty_key.npz", {{"", Ramp({1})}}, false), InvalidArgument);
  CHECK_FALSE(std::filesystem::exists(dir / "dup.npz"));

  // Every truncation and many single-byte corruptions of a valid archive fail cleanly.
  std::string good = HandZip({{"a.npy", SerializeNpy(Ramp({5, 5})), true, false},
                              {"b.npy", SerializeNpy(Ramp({3})), false, true}});
  auto check_clean = [&](const std::string& bytes) {
    auto path = dir / "c.npz";
    WriteBytes(path, bytes);
    try {
      NpzReader r(path);
      for (const auto& key : r.Keys()) {
        NpyArray a = r.Read(key);
        REQUIRE(a.data.size() == a.NumElements() * a.item_size);
      }
    } catch (const FormatError& e) {
      REQUIRE(std::string(e.what()).find(path.string()) == 0);
    }
  };
  for (size_t n = 0; n < good.size(); n += 7) check_clean(good.substr(0, n));
  for (size_t pos = 0; pos < good.size(); pos += 3) {
    std::string corrupt = good;
    corrupt[pos] = static_cast<char>(corrupt[pos] ^ 0x5A);
    check_clean(corrupt);
  }
}

// Written by numpy 1.24: np.savez_compressed(f, x=np.arange(5, dtype='f8').reshape(5, 1),
// v=np.array([True, False])).
const unsigned char kNumpySavezCompressed[] = {
    0x50, 0x4b, 0x03, 0x04, 0x14, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x21, 0x00, 0x6c, 0xa4,
    0x3b, 0x18, 0x54, 0x00, 0x00, 0x00, 0xa8, 0x00, 0x00, 0x00, 0x05, 0x00, 0x14, 0x00, 0x78, 0x2e,
    0x6e, 0x70, 0x79, 0x01, 0x00, 0x10, 0x00, 0xa8, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x54,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x9b, 0xec, 0x17, 0xea, 0x1b, 0x10, 0xc9, 0xc8, 0x50,
    0xc6, 0x50, 0xad, 0x9e, 0x92, 0x5a, 0x9c, 0x5c, 0xa4, 0x6e, 0xa5, 0xa0, 0x6e, 0x93, 0x66, 0xa1,
    0xae, 0xa3, 0xa0, 0x9e, 0x96, 0x5f, 0x54, 0x52, 0x94, 0x98, 0x17, 0x9f, 0x5f, 0x94, 0x92, 0x0a,
    0x12, 0x77, 0x4b, 0xcc, 0x29, 0x4e, 0x05, 0x8a, 0x17, 0x67, 0x24, 0x16, 0xa4, 0x02, 0xf9, 0x1a,
    0xa6, 0x3a, 0x0a, 0x86, 0x9a, 0x3a, 0x0a, 0xb5, 0x0a, 0x64, 0x03, 0x2e, 0x06, 0x14, 0xf0, 0xc1,
    0x1e, 0xca, 0x70, 0x80, 0x50, 0x1c, 0x50, 0x5a, 0xc0, 0x01, 0x00, 0x50, 0x4b, 0x03, 0x04, 0x14,
    0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x21, 0x00, 0xee, 0x19, 0xbb, 0x5d, 0x46, 0x00, 0x00,
    0x00, 0x82, 0x00, 0x00, 0x00, 0x05, 0x00, 0x14, 0x00, 0x76, 0x2e, 0x6e, 0x70, 0x79, 0x01, 0x00,
    0x10, 0x00, 0x82, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x46, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x9b, 0xec, 0x17, 0xea, 0x1b, 0x10, 0xc9, 0xc8, 0x50, 0xc6, 0x50, 0xad, 0x9e, 0x92,
    0x5a, 0x9c, 0x5c, 0xa4, 0x6e, 0xa5, 0xa0, 0x5e, 0x93, 0x64, 0xa8, 0xae, 0xa3, 0xa0, 0x9e, 0x96,
    0x5f, 0x54, 0x52, 0x94, 0x98, 0x17, 0x9f, 0x5f, 0x94, 0x92, 0x0a, 0x12, 0x77, 0x4b, 0xcc, 0x29,
    0x4e, 0x05, 0x8a, 0x17, 0x67, 0x24, 0x16, 0xa4, 0x02, 0xf9, 0x1a, 0x46, 0x3a, 0x9a, 0x3a, 0x0a,
    0xb5, 0x0a, 0x14, 0x00, 0x2e, 0x46, 0x06, 0x00, 0x50, 0x4b, 0x01, 0x02, 0x14, 0x03, 0x14, 0x00,
    0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x21, 0x00, 0x6c, 0xa4, 0x3b, 0x18, 0x54, 0x00, 0x00, 0x00,
    0xa8, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x80, 0x01, 0x00, 0x00, 0x00, 0x00, 0x78, 0x2e, 0x6e, 0x70, 0x79, 0x50, 0x4b, 0x01, 0x02, 0x14,
    0x03, 0x14, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x21, 0x00, 0xee, 0x19, 0xbb, 0x5d, 0x46,
    0x00, 0x00, 0x00, 0x82, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x80, 0x01, 0x8b, 0x00, 0x00, 0x00, 0x76, 0x2e, 0x6e, 0x70, 0x79, 0x50, 0x4b,
    0x05, 0x06, 0x00, 0x00, 0x00, 0x00, 0x02, 0x00, 0x02, 0x00, 0x66, 0x00, 0x00, 0x00, 0x08, 0x01,
    0x00, 0x00, 0x00, 0x00,
};

TEST_CASE("npz_reads_numpy_savez_compressed") {
  auto dir = test::ScratchDir("npz_numpy");
  WriteBytes(dir / "numpy.npz",
             std::string(reinterpret_cast<const char*>(kNumpySavezCompressed),
                         sizeof(kNumpySavezCompressed)));
  NpzReader reader(dir / "numpy.npz");
  CHECK(reader.Keys() == std::vector<std::string>{"x", "v"});
  CHECK(reader.ReadExpect("x", {5, 1}).ToDouble() == std::vector<double>{0, 1, 2, 3, 4});
  NpyArray v = reader.Read("v");
  CHECK(v.dtype == DType::kBool);
  CHECK(v.ToBool() == std::vector<uint8_t>{1, 0});
}

TEST_CASE("npz_reads_real_lsfodyssey_sequence") {
  // Written by numpy (np.savez_compressed, zip64 local headers).
  auto dir = test::SharedDir() / "data/real/lsfodyssey_egobody_000005";
  NpzReader track(dir / "track.npz");
  CHECK(track.Keys() == std::vector<std::string>{"track_g"});
  NpyArray g = track.ReadExpect("track_g", {40, 256, 5});
  CHECK(g.dtype == DType::kFloat32);
  std::vector<float> v = g.ToFloat();
  // Columns 3 and 4 are the visible / valid flags: each entry is exactly 0 or 1.
  size_t visible = 0;
  for (size_t i = 0; i < v.size(); i += 5) {
    REQUIRE((v[i + 3] == 0.0f || v[i + 3] == 1.0f));
    REQUIRE((v[i + 4] == 0.0f || v[i + 4] == 1.0f));
    visible += v[i + 3] == 1.0f;
  }
  CHECK(visible > 0);

  NpzReader intris(dir / "intris.npz");
  CHECK(intris.Has("intris"));
  CHECK(intris.Has("extris"));
  NpyArray k = intris.ReadExpect("intris", {1, 40, 3, 3});
  std::vector<double> kd = k.ToDouble();
  // A pinhole intrinsic matrix: positive focal lengths, last row (0, 0, 1).
  CHECK(kd[0] > 0);
  CHECK(kd[4] > 0);
  CHECK(kd[6] == 0);
  CHECK(kd[7] == 0);
  CHECK(kd[8] == 1);
  NpyArray e = intris.ReadExpect("extris", {1, 40, 4, 4});
  std::vector<double> ed = e.ToDouble();
  CHECK(ed[15] == 1);

  NpzReader deps(dir / "deps.npz");
  NpyArray d = deps.ReadExpect("deps", {40, 1, 540, 960});
  CHECK(d.dtype == DType::kFloat16);
  std::vector<float> depth = d.ToFloat();
  size_t positive = 0;
  for (float z : depth) positive += z > 0.0f && z < 1000.0f;
  CHECK(positive > depth.size() / 2);
}

}  // namespace
}  // namespace lt3d
