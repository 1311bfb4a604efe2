// The bad-input matrix of the lt3d binary: every input of `lt3d eval`, `lt3d lift` and
// `lt3d info` (HDF5 videos and predictions, TAP-Vid npz predictions) broken in one way at a time —
// missing, empty, truncated, wrong magic, wrong dtype, wrong shape, NaN/inf values, negative or
// zero depth, mismatched track counts, query frame out of range, zero focal length. Each must
// fail with exit code 1 and ONE line "lt3d: error: ..." that names the file (by the path it was
// given, which only the broken file has) and the problem,
// and leave no output file behind (not even a temp file). The bad files are corrupted copies of
// good ones written by `lt3d synth` and `lt3d lift`.
#include <hdf5.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "core/npy.h"
#include "core/npz.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using test::RunLt3d;

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// Rewrites every element of an existing numeric dataset (converted through double).
void EditDataset(const fs::path& path, const std::string& dataset, const std::function<void(std::vector<double>&)>& edit) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(file >= 0);
  const hid_t set = H5Dopen2(file, dataset.c_str(), H5P_DEFAULT);
  REQUIRE(set >= 0);
  const hid_t space = H5Dget_space(set);
  std::vector<double> values(static_cast<size_t>(H5Sget_simple_extent_npoints(space)));
  REQUIRE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
  edit(values);
  REQUIRE(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0);
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(file);
}

// Replaces a dataset by a zero-filled one of another shape and type.
void ReplaceDataset(const fs::path& path, const std::string& dataset, const std::vector<hsize_t>& dims, hid_t type) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(file >= 0);
  REQUIRE(H5Ldelete(file, dataset.c_str(), H5P_DEFAULT) >= 0);
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t set = H5Dcreate2(file, dataset.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(set >= 0);
  H5Dclose(set);
  H5Sclose(space);
  H5Fclose(file);
}

std::vector<hsize_t> Dims(const fs::path& path, const std::string& dataset) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t set = H5Dopen2(file, dataset.c_str(), H5P_DEFAULT);
  const hid_t space = H5Dget_space(set);
  std::vector<hsize_t> dims(static_cast<size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  H5Dclose(set);
  H5Fclose(file);
  return dims;
}

// The good inputs, written once: a 6-frame video with 16 tracks, its lifted GT prediction, the
// prediction of the same video with 8 tracks, and a TAP-Vid npz prediction.
struct Fixture {
  fs::path dir;
  fs::path video;       // good/kubric_seed3.h5
  fs::path pred;        // good/pred/kubric_seed3.h5
  fs::path pred_fewer;  // good/pred8/kubric_seed3.h5, 8 tracks
  fs::path pred_npz;    // good/kubric_seed3.npz, TAP-Vid 2D layout

  static const Fixture& Get() {
    static const Fixture fixture = Make();
    return fixture;
  }

 private:
  static Fixture Make() {
    Fixture f;
    // One folder per process: CTest runs each case as its own process, in parallel with -j.
    f.dir = test::ScratchDir("bad_input_" + std::to_string(::getpid()));
    const fs::path good = f.dir / "good";
    const std::string size = " --frames 6 --width 48 --height 48 --seed 3 --preset kubric";
    auto run = RunLt3d("--quiet synth" + size + " --tracks 16 --out " + good.string());
    REQUIRE(run.exit_code == 0);
    f.video = good / "kubric_seed3.h5";
    f.pred = good / "pred" / "kubric_seed3.h5";
    run = RunLt3d("--quiet lift --data " + f.video.string() + " --out " + f.pred.string());
    REQUIRE(run.exit_code == 0);
    run = RunLt3d("--quiet synth" + size + " --tracks 8 --out " + (good / "v8").string());
    REQUIRE(run.exit_code == 0);
    f.pred_fewer = good / "pred8" / "kubric_seed3.h5";
    run = RunLt3d("--quiet lift --data " + (good / "v8" / "kubric_seed3.h5").string() + " --out " +
                  f.pred_fewer.string());
    REQUIRE(run.exit_code == 0);
    // TAP-Vid 2D prediction layout (formats.md): tracks (N, T, 2) pixels, occluded (N, T).
    std::vector<float> tracks(16 * 6 * 2, 10.0f);
    std::vector<uint8_t> occluded(16 * 6, 0);
    f.pred_npz = good / "kubric_seed3.npz";
    WriteNpz(f.pred_npz,
             {{"tracks", NpyArray::FromFloat({16, 6, 2}, tracks.data())},
              {"occluded", NpyArray::FromBool({16, 6}, occluded.data())}},
             false);
    return f;
  }
};

// A copy of `good` under bad/<case>/, corrupted by `corrupt`.
fs::path BadCopy(const fs::path& good, const std::string& name, const std::function<void(const fs::path&)>& corrupt) {
  const fs::path dir = Fixture::Get().dir / "bad" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path path = dir / good.filename();
  fs::copy_file(good, path);
  corrupt(path);
  return path;
}

// Runs `args`, which writes into `out_dir`, and checks the failure contract. `file` is the broken
// input's full path: its base name is shared with the GT, the prediction and the other broken
// copies (all kubric_seed3.*), so only the folder tells which file the message names.
void ExpectOneLineError(const std::string& args,
                        const fs::path& out_dir,
                        const fs::path& file,
                        const std::vector<std::string>& problem_any_of) {
  fs::remove_all(out_dir);
  const auto run = RunLt3d(args);
  INFO("lt3d " << args);
  INFO("output: " << run.output);
  CHECK(run.exit_code == 1);
  std::string text = run.output;
  while (!text.empty() && text.back() == '\n') text.pop_back();
  CHECK(text.find('\n') == std::string::npos);
  CHECK(text.rfind("lt3d: error: ", 0) == 0);
  CHECK(text.find(file.string()) != std::string::npos);
  const std::string lower = Lower(text);
  CHECK(std::any_of(problem_any_of.begin(), problem_any_of.end(),
                    [&](const std::string& word) { return lower.find(Lower(word)) != std::string::npos; }));
  // No partial output: the output folder holds nothing (no result, no temp file).
  if (fs::exists(out_dir)) {
    for (const auto& entry : fs::recursive_directory_iterator(out_dir)) {
      CHECK_FALSE(entry.is_regular_file());
      INFO(entry.path());
    }
  }
}

void Truncate(const fs::path& path) {
  const std::string bytes = ReadBytes(path);
  WriteBytes(path, bytes.substr(0, bytes.size() / 2));
}
void Empty(const fs::path& path) { WriteBytes(path, ""); }
void BreakMagic(const fs::path& path) {
  std::string bytes = ReadBytes(path);
  bytes.replace(0, 8, "NOTMAGIC");
  WriteBytes(path, bytes);
}

// Each input is run through every command that reads it.
struct Reader {
  std::string what;
  std::function<std::string(const fs::path& input, const fs::path& out_dir)> args;
};

std::vector<Reader> VideoReaders() {
  const Fixture& f = Fixture::Get();
  return {
      {"eval --gt",
       [&f](const fs::path& in, const fs::path& out) {
         return "eval --gt " + in.string() + " --pred " + f.pred.string() + " --out " + (out / "results.json").string();
       }},
      {"lift --data",
       [](const fs::path& in, const fs::path& out) {
         return "lift --data " + in.string() + " --out " + (out / "pred.h5").string();
       }},
  };
}

std::vector<Reader> PredictionReaders() {
  const Fixture& f = Fixture::Get();
  return {
      {"eval --pred",
       [&f](const fs::path& in, const fs::path& out) {
         return "eval --gt " + f.video.string() + " --pred " + in.string() + " --out " + (out / "results.json").string();
       }},
  };
}

void ExpectAllReadersFail(const std::vector<Reader>& readers,
                          const fs::path& input,
                          const std::vector<std::string>& problem_any_of) {
  for (const Reader& reader : readers) {
    INFO("reader: " << reader.what);
    const fs::path out = input.parent_path() / "out";
    ExpectOneLineError(reader.args(input, out), out, input, problem_any_of);
  }
}

TEST_CASE("bad input: a missing file is one error line naming it") {
  const Fixture& f = Fixture::Get();
  const fs::path missing = f.dir / "bad" / "missing" / "kubric_seed3.h5";
  fs::create_directories(missing.parent_path());
  ExpectAllReadersFail(VideoReaders(), missing, {"no such file"});
  ExpectAllReadersFail(PredictionReaders(), missing, {"no such file"});
  ExpectOneLineError("info " + missing.string(), missing.parent_path() / "out", missing, {"no such file"});
}

TEST_CASE("bad input: empty, truncated and wrong-magic files are reported, never crash") {
  const Fixture& f = Fixture::Get();
  const std::vector<std::pair<std::string, std::function<void(const fs::path&)>>> damages = {
      {"empty", Empty}, {"truncated", Truncate}, {"magic", BreakMagic}};
  for (const auto& [name, damage] : damages) {
    SECTION(name) {
      const std::vector<std::string> problem = {"empty", "truncated", "damaged", "not an hdf5", "not an lt3d",
                                                "unrecognised", "neither", "not a valid"};
      const fs::path video = BadCopy(f.video, "video_" + name, damage);
      ExpectAllReadersFail(VideoReaders(), video, problem);
      const fs::path pred = BadCopy(f.pred, "pred_" + name, damage);
      ExpectAllReadersFail(PredictionReaders(), pred, problem);
      const fs::path npz = BadCopy(f.pred_npz, "npz_" + name, damage);
      ExpectAllReadersFail(PredictionReaders(), npz, problem);
      ExpectOneLineError("info " + video.string(), video.parent_path() / "out", video, problem);
      ExpectOneLineError("info " + npz.string(), npz.parent_path() / "out", npz, problem);
    }
  }
}

TEST_CASE("bad input: wrong dtype and wrong shape name the dataset and what was expected") {
  const Fixture& f = Fixture::Get();
  SECTION("prediction /tracks/xyz stored as strings") {
    const auto dims = Dims(f.pred, "/tracks/xyz");
    const hid_t string_type = H5Tcopy(H5T_C_S1);
    H5Tset_size(string_type, 4);
    const fs::path pred = BadCopy(f.pred, "pred_dtype", [&](const fs::path& p) {
      ReplaceDataset(p, "/tracks/xyz", dims, string_type);
    });
    H5Tclose(string_type);
    ExpectAllReadersFail(PredictionReaders(), pred, {"/tracks/xyz"});
  }
  SECTION("prediction /tracks/xyz with 2 coordinates") {
    auto dims = Dims(f.pred, "/tracks/xyz");
    dims.back() = 2;
    const fs::path pred = BadCopy(f.pred, "pred_shape", [&](const fs::path& p) {
      ReplaceDataset(p, "/tracks/xyz", dims, H5T_IEEE_F32LE);
    });
    ExpectAllReadersFail(PredictionReaders(), pred, {"/tracks/xyz"});
  }
  SECTION("video /camera/K of 3x4 matrices") {
    auto dims = Dims(f.video, "/camera/K");
    dims.back() = 4;
    const fs::path video = BadCopy(f.video, "video_shape", [&](const fs::path& p) {
      ReplaceDataset(p, "/camera/K", dims, H5T_IEEE_F64LE);
    });
    ExpectAllReadersFail(VideoReaders(), video, {"/camera/K"});
  }
  SECTION("npz prediction tracks as byte strings") {
    const fs::path npz = BadCopy(f.pred_npz, "npz_dtype", [](const fs::path& p) {
      WriteNpz(p, {{"tracks", NpyArray::FromBytes({"a", "b"})}, {"occluded", NpyArray::FromBytes({"c"})}}, false);
    });
    ExpectAllReadersFail(PredictionReaders(), npz, {"tracks"});
  }
  SECTION("npz prediction tracks of the wrong rank") {
    const std::vector<float> values(16 * 6, 1.0f);
    const fs::path npz = BadCopy(f.pred_npz, "npz_shape", [&](const fs::path& p) {
      WriteNpz(p, {{"tracks", NpyArray::FromFloat({16, 6}, values.data())},
                   {"occluded", NpyArray::FromFloat({16, 6}, values.data())}},
               false);
    });
    ExpectAllReadersFail(PredictionReaders(), npz, {"tracks"});
  }
}

TEST_CASE("bad input: NaN and infinite values where numbers are required") {
  const Fixture& f = Fixture::Get();
  SECTION("NaN camera pose") {
    const fs::path video = BadCopy(f.video, "video_nan_pose", [](const fs::path& p) {
      EditDataset(p, "/camera/cam_from_world", [](std::vector<double>& v) { v[3] = std::nan(""); });
    });
    ExpectAllReadersFail(VideoReaders(), video, {"cam_from_world", "finite", "nan"});
  }
  SECTION("infinite intrinsics") {
    const fs::path video = BadCopy(f.video, "video_inf_k", [](const fs::path& p) {
      EditDataset(p, "/camera/K", [](std::vector<double>& v) { v[2] = HUGE_VAL; });
    });
    ExpectAllReadersFail(VideoReaders(), video, {"/camera/K", "intrinsics", "finite", "inf"});
  }
}

TEST_CASE("bad input: zero focal length, out-of-range query frames") {
  const Fixture& f = Fixture::Get();
  SECTION("zero focal length") {
    const fs::path video = BadCopy(f.video, "video_zero_focal", [](const fs::path& p) {
      EditDataset(p, "/camera/K", [](std::vector<double>& v) { v[0] = 0; });
    });
    ExpectAllReadersFail(VideoReaders(), video, {"focal", "fx", "intrinsics"});
  }
  SECTION("query frame past the last frame") {
    const fs::path video = BadCopy(f.video, "video_query_frame", [](const fs::path& p) {
      EditDataset(p, "/tracks/query_frame", [](std::vector<double>& v) { v[0] = 99; });
    });
    ExpectAllReadersFail(VideoReaders(), video, {"query_frame", "query frame"});
  }
}

// Depth 0 means "no depth" (formats.md) and lifting treats negative depth the same way: such a
// video lifts, and the summary line says that no point could be sampled.
TEST_CASE("bad input: zero or negative depth everywhere lifts with every point counted as no depth") {
  const Fixture& f = Fixture::Get();
  const std::vector<std::pair<std::string, double>> depths = {{"zero", 0.0}, {"negative", -1.0}};
  for (const auto& [name, sign] : depths) {
    const fs::path video = BadCopy(f.video, "video_" + name + "_depth", [sign = sign](const fs::path& p) {
      EditDataset(p, "/frames/depth", [sign](std::vector<double>& v) { for (double& d : v) d *= sign; });
    });
    const auto run = RunLt3d("lift --data " + video.string() + " --out " + (video.parent_path() / "pred.h5").string());
    INFO(run.output);
    CHECK(run.exit_code == 0);
    CHECK(run.output.find("sampled 0, no depth") != std::string::npos);
  }
}

TEST_CASE("bad input: a prediction with other track or frame counts than the GT") {
  const Fixture& f = Fixture::Get();
  const fs::path out = f.dir / "bad" / "mismatch" / "out";
  ExpectOneLineError("eval --gt " + f.video.string() + " --pred " + f.pred_fewer.string() + " --out " +
                         (out / "results.json").string(),
                     out, f.pred_fewer, {"8 tracks"});
}

}  // namespace
}  // namespace lt3d
