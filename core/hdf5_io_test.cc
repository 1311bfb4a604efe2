#include "core/hdf5_io.h"

#include <hdf5.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <future>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {
namespace fs = std::filesystem;

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size()) return false;
  const cv::Mat ca = a.isContinuous() ? a : a.clone(), cb = b.isContinuous() ? b : b.clone();
  return std::memcmp(ca.data, cb.data, ca.total() * ca.elemSize()) == 0;
}

FrameData RandomFrame(std::mt19937& rng, int height, int width, bool optional_images) {
  std::uniform_real_distribution<float> depth(0.5f, 20.f), unit(-1.f, 1.f);
  FrameData f;
  f.rgb.create(height, width, CV_8UC3);
  for (size_t i = 0; i < f.rgb.total() * 3; ++i) f.rgb.data[i] = static_cast<uint8_t>(rng());
  f.depth.create(height, width, CV_32FC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) f.depth.at<float>(y, x) = depth(rng);
  if (optional_images) {
    f.mask.create(height, width, CV_32SC1);
    f.normals.create(height, width, CV_32FC3);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        f.mask.at<int32_t>(y, x) = static_cast<int32_t>(rng() % 7);
        f.normals.at<cv::Vec3f>(y, x) = cv::Vec3f(unit(rng), unit(rng), unit(rng));
      }
    }
  }
  return f;
}

TrackSet RandomTracks(std::mt19937& rng, int n, int t) {
  std::uniform_real_distribution<float> coord(-5.f, 5.f), pixel(0.f, 40.f);
  TrackSet tracks(n, t);
  for (float& v : tracks.xyz) v = coord(rng);
  for (float& v : tracks.uv) v = pixel(rng);
  for (uint8_t& v : tracks.occluded) v = rng() % 2;
  for (uint8_t& v : tracks.valid) v = rng() % 4 != 0;
  for (int i = 0; i < n; ++i) tracks.query_frame[i] = static_cast<int32_t>(rng() % (t + 1)) - 1;
  for (float& v : tracks.query_xyz) v = coord(rng);
  for (float& v : tracks.query_uv) v = pixel(rng);
  return tracks;
}

// A small random sequence: frames in memory, one camera per frame, optional GT tracks.
Sequence RandomSequence(
    unsigned seed, int num_frames, int height, int width, bool optional_images, int num_tracks) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sequence seq;
  seq.name = "random_" + std::to_string(seed);
  seq.source_format = "synth";
  seq.width = width;
  seq.height = height;
  std::vector<FrameData> frames;
  for (int t = 0; t < num_frames; ++t) {
    frames.push_back(RandomFrame(rng, height, width, optional_images));
    Camera cam;
    cam.intrinsics = Intrinsics::FromMatrix(Eigen::Matrix3d::Identity(), width, height);
    cam.intrinsics.fx = 30 + u(rng);
    cam.intrinsics.fy = 31 + u(rng);
    cam.intrinsics.cx = width / 2.0 + u(rng);
    cam.intrinsics.cy = height / 2.0 + u(rng);
    cam.cam_from_world = Rigid3(Eigen::Quaterniond(1, u(rng), u(rng), u(rng)),
                                Eigen::Vector3d(u(rng), u(rng), u(rng)));
    seq.cameras.push_back(cam);
  }
  seq.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  if (num_tracks > 0) seq.gt = RandomTracks(rng, num_tracks, num_frames);
  return seq;
}

void RequireSameTracks(const TrackSet& a, const TrackSet& b) {
  REQUIRE(a.num_tracks == b.num_tracks);
  REQUIRE(a.num_frames == b.num_frames);
  CHECK(a.xyz == b.xyz);
  CHECK(a.uv == b.uv);
  CHECK(a.occluded == b.occluded);
  CHECK(a.valid == b.valid);
  CHECK(a.query_frame == b.query_frame);
  CHECK(a.query_xyz == b.query_xyz);
  CHECK(a.query_uv == b.query_uv);
}

// The message of the lt3d::Error that `f` throws, or "" when it throws none.
template <typename ErrorType, typename F>
std::string ErrorMessage(F&& f) {
  try {
    f();
  } catch (const ErrorType& e) {
    return e.what();
  }
  return "";
}

// Runs one HDF5 C API edit on an existing file (the tests' way to damage files on purpose).
template <typename F>
void EditFile(const fs::path& path, F&& edit) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(file >= 0);
  edit(file);
  REQUIRE(H5Fclose(file) >= 0);
}

TEST_CASE("hdf5_sequence_round_trip_is_bit_exact", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_round_trip");
  const fs::path path = dir / "seq.h5";
  Sequence seq = RandomSequence(7, 5, 12, 17, true, 9);
  seq.query_mode = QueryMode::kStrided;
  WriteSequenceHdf5(path, seq);

  const Sequence back = ReadSequenceHdf5(path);
  CHECK(back.name == seq.name);
  CHECK(back.source_format == "synth");
  CHECK(back.width == 17);
  CHECK(back.height == 12);
  CHECK(back.query_mode == QueryMode::kStrided);
  REQUIRE(back.NumFrames() == 5);
  REQUIRE(back.frames->NumFrames() == 5);
  for (int t = 0; t < 5; ++t) {
    CHECK(back.cameras[t].intrinsics.Matrix() == seq.cameras[t].intrinsics.Matrix());
    CHECK(back.cameras[t].intrinsics.width == 17);
    CHECK(back.cameras[t].intrinsics.height == 12);
    CHECK(back.cameras[t].cam_from_world.Matrix().isApprox(seq.cameras[t].cam_from_world.Matrix(),
                                                           1e-12));
    const FrameData a = seq.Frame(t), b = back.Frame(t);
    CHECK(SameBytes(a.rgb, b.rgb));
    CHECK(SameBytes(a.depth, b.depth));
    CHECK(SameBytes(a.mask, b.mask));
    CHECK(SameBytes(a.normals, b.normals));
  }
  REQUIRE(back.gt.has_value());
  RequireSameTracks(*seq.gt, *back.gt);
  CHECK(back.Validate().empty());

  QueryMode mode = QueryMode::kFirst;
  RequireSameTracks(*seq.gt, ReadTrackSetHdf5(path, &mode));
  CHECK(mode == QueryMode::kStrided);

  const Hdf5Header header = ReadHdf5Header(path);
  CHECK(header.schema_version == 1);
  CHECK(header.kind == "sequence");
  CHECK(header.name == seq.name);
  CHECK(IsLt3dHdf5(path));
}

TEST_CASE("hdf5_sequence_read_can_skip_masks_and_normals", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_skip_images");
  const fs::path path = dir / "seq.h5";
  const Sequence seq = RandomSequence(8, 3, 6, 5, true, 4);
  WriteSequenceHdf5(path, seq);
  SequenceReadOptions options;
  options.normals = false;
  const Sequence no_normals = ReadSequenceHdf5(path, options);
  options.mask = false;
  const Sequence neither = ReadSequenceHdf5(path, options);
  for (int t = 0; t < 3; ++t) {
    const FrameData a = seq.Frame(t), b = no_normals.Frame(t), c = neither.Frame(t);
    REQUIRE_FALSE(a.mask.empty());
    REQUIRE_FALSE(a.normals.empty());
    CHECK(SameBytes(a.rgb, b.rgb));
    CHECK(SameBytes(a.depth, b.depth));
    CHECK(SameBytes(a.mask, b.mask));
    CHECK(b.normals.empty());
    CHECK(SameBytes(a.rgb, c.rgb));
    CHECK(SameBytes(a.depth, c.depth));
    CHECK(c.mask.empty());
    CHECK(c.normals.empty());
  }
  RequireSameTracks(*seq.gt, *neither.gt);
  // A skipped image is still checked: a misshapen normals dataset fails the read either way.
  const fs::path bad = dir / "bad.h5";
  WriteSequenceHdf5(bad, seq);
  EditFile(bad, [](hid_t file) {
    REQUIRE(H5Ldelete(file, "/frames/normals", H5P_DEFAULT) >= 0);
    const hsize_t dims[3] = {3, 6, 5};
    const hid_t space = H5Screate_simple(3, dims, nullptr);
    const hid_t ds = H5Dcreate2(file, "/frames/normals", H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(ds >= 0);
    H5Dclose(ds);
    H5Sclose(space);
  });
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadSequenceHdf5(bad, options); }),
             Catch::Contains("bad.h5") && Catch::Contains("/frames/normals"));
}

TEST_CASE("hdf5_files_hold_no_modification_times_so_the_same_content_gives_the_same_bytes", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_same_bytes");
  const Sequence seq = RandomSequence(5, 3, 6, 5, true, 2);
  WriteSequenceHdf5(dir / "a.h5", seq);
  Prediction pred;
  pred.method = "m";
  pred.tracks = *seq.gt;
  WritePredictionHdf5(dir / "pa.h5", pred, seq.name);
  // HDF5 stamps object headers in whole seconds: a second later, a stamped file would differ.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  WriteSequenceHdf5(dir / "b.h5", seq);
  WritePredictionHdf5(dir / "pb.h5", pred, seq.name);
  CHECK(ReadFileBytes(dir / "a.h5") == ReadFileBytes(dir / "b.h5"));
  CHECK(ReadFileBytes(dir / "pa.h5") == ReadFileBytes(dir / "pb.h5"));
  // And no object of the file carries a time (the root group, groups, datasets).
  const hid_t file = H5Fopen((dir / "a.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  for (const char* object : {"/", "/camera", "/frames", "/frames/rgb", "/tracks/xyz"}) {
    INFO(object);
    H5O_info_t info;  // HDF5 1.10's (Debian 12)
    REQUIRE(H5Oget_info_by_name2(file, object, &info, H5O_INFO_TIME, H5P_DEFAULT) >= 0);
    CHECK(info.mtime == 0);
    CHECK(info.ctime == 0);
  }
  H5Fclose(file);
}

TEST_CASE("hdf5_sequence_without_optional_images_or_tracks", "[hdf5]") {
  const fs::path path = test::ScratchDir("hdf5_minimal") / "seq.h5";
  const Sequence seq = RandomSequence(3, 2, 4, 6, false, 0);
  WriteSequenceHdf5(path, seq, {0, "", QueryMode::kFirst});
  const Sequence back = ReadSequenceHdf5(path);
  CHECK_FALSE(back.gt.has_value());
  const FrameData f = back.Frame(1);
  CHECK(SameBytes(f.rgb, seq.Frame(1).rgb));
  CHECK(SameBytes(f.depth, seq.Frame(1).depth));
  CHECK(f.mask.empty());
  CHECK(f.normals.empty());
  CHECK_THROWS_AS(back.Frame(2), InvalidArgument);
  CHECK_THROWS_AS(ReadTrackSetHdf5(path), FormatError);
}

TEST_CASE("hdf5_prediction_round_trip_is_bit_exact", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_prediction");
  std::mt19937 rng(11);
  Prediction pred;
  pred.tracks = RandomTracks(rng, 13, 6);
  pred.method = "static_baseline";
  std::uniform_real_distribution<float> p01(0.f, 1.f);
  for (int i = 0; i < 13 * 6; ++i) pred.occlusion_score.push_back(p01(rng));

  WritePredictionHdf5(dir / "with_score.h5", pred, "video/a");
  std::string video;
  const Prediction back = ReadPredictionHdf5(dir / "with_score.h5", &video);
  CHECK(video == "video/a");
  CHECK(back.method == "static_baseline");
  RequireSameTracks(pred.tracks, back.tracks);
  CHECK(back.occlusion_score == pred.occlusion_score);

  pred.occlusion_score.clear();
  WritePredictionHdf5(dir / "no_score.h5", pred, "video/b");
  CHECK(ReadPredictionHdf5(dir / "no_score.h5").occlusion_score.empty());

  // A prediction is not a sequence.
  const std::string msg = ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "no_score.h5"); });
  CHECK_THAT(
      msg,
      Catch::Contains("kind") && Catch::Contains("prediction") && Catch::Contains("no_score.h5"));

  pred.occlusion_score.assign(5, 0.f);
  CHECK_THROWS_AS(WritePredictionHdf5(dir / "bad.h5", pred, "v"), InvalidArgument);
  CHECK_FALSE(fs::exists(dir / "bad.h5"));
}

TEST_CASE("hdf5_scene_flow_pairs_round_trip", "[hdf5]") {
  const fs::path path = test::ScratchDir("hdf5_sceneflow") / "pairs.h5";
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3.f, 3.f);
  std::vector<SceneFlowPair> pairs(3);
  for (int i = 0; i < 3; ++i) {
    SceneFlowPair& p = pairs[i];
    p.name = "ft3d/" + std::to_string(i);
    p.pc1.resize(20 + i, 3);
    p.flow.resize(20 + i, 3);
    p.pc2.resize(15, 3);
    for (int r = 0; r < p.pc1.rows(); ++r)
      for (int c = 0; c < 3; ++c) p.pc1(r, c) = u(rng), p.flow(r, c) = u(rng);
    for (int r = 0; r < 15; ++r)
      for (int c = 0; c < 3; ++c) p.pc2(r, c) = u(rng);
    if (i == 1) {
      p.rgb1 = p.pc1.cwiseAbs() / 3.f;
      p.rgb2 = p.pc2.cwiseAbs() / 3.f;
      p.valid.assign(p.pc1.rows(), 1);
      p.valid[3] = 0;
      p.intrinsics = Intrinsics::FromMatrix(Eigen::Matrix3d::Identity() * 2, 64, 48);
    }
  }
  WriteSceneFlowPairsHdf5(path, pairs);
  const std::vector<SceneFlowPair> back = ReadSceneFlowPairsHdf5(path);
  REQUIRE(back.size() == 3);
  for (int i = 0; i < 3; ++i) {
    CHECK(back[i].name == pairs[i].name);
    CHECK(back[i].pc1 == pairs[i].pc1);
    CHECK(back[i].pc2 == pairs[i].pc2);
    CHECK(back[i].flow == pairs[i].flow);
    CHECK(back[i].rgb1 == pairs[i].rgb1);
    CHECK(back[i].rgb2 == pairs[i].rgb2);
    CHECK(back[i].valid == pairs[i].valid);
    CHECK(back[i].intrinsics.Matrix() == pairs[i].intrinsics.Matrix());
    CHECK(back[i].intrinsics.width == pairs[i].intrinsics.width);
  }
  CHECK(ReadHdf5Header(path).kind == "sceneflow");

  WriteSceneFlowPairsHdf5(path, {});
  CHECK(ReadSceneFlowPairsHdf5(path).empty());
}

TEST_CASE("hdf5_frames_are_read_lazily_one_hyperslab_per_frame", "[hdf5]") {
  const fs::path path = test::ScratchDir("hdf5_lazy") / "seq.h5";
  const Sequence seq = RandomSequence(21, 10, 8, 10, false, 4);
  // The writer pulls each frame exactly once.
  std::vector<std::atomic<int>> loads(10);
  Sequence counted = seq;
  counted.frames = std::make_shared<LambdaFrames>(10, [&](int t) {
    ++loads[t];
    return seq.Frame(t);
  });
  WriteSequenceHdf5(path, counted);
  for (int t = 0; t < 10; ++t) CHECK(loads[t] == 1);

  // Overwrite the stored chunk of frame 0 of /frames/rgb with garbage: frame 3 still reads,
  // which it could not if the reader touched frame 0; frame 0 fails with a FormatError.
  haddr_t address = 0;
  hsize_t chunk_bytes = 0;
  EditFile(path, [&](hid_t file) {
    const hid_t ds = H5Dopen2(file, "/frames/rgb", H5P_DEFAULT);
    REQUIRE(ds >= 0);
    const hsize_t offset[4] = {0, 0, 0, 0};
    unsigned filter_mask = 0;
    REQUIRE(H5Dget_chunk_info_by_coord(ds, offset, &filter_mask, &address, &chunk_bytes) >= 0);
    H5Dclose(ds);
  });
  REQUIRE(chunk_bytes > 0);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(address));
    const std::string garbage(chunk_bytes, '\x5a');
    f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }

  const Sequence back = ReadSequenceHdf5(path);
  CHECK(SameBytes(back.Frame(3).rgb, seq.Frame(3).rgb));
  CHECK(SameBytes(back.Frame(3).depth, seq.Frame(3).depth));
  const std::string msg = ErrorMessage<FormatError>([&] { back.Frame(0); });
  CHECK_THAT(msg, Catch::Contains("frame 0") && Catch::Contains("/frames/rgb"));
}

TEST_CASE("hdf5_frames_can_be_loaded_from_several_threads", "[hdf5]") {
  const fs::path path = test::ScratchDir("hdf5_threads") / "seq.h5";
  const Sequence seq = RandomSequence(8, 12, 6, 9, true, 0);
  WriteSequenceHdf5(path, seq);
  const Sequence back = ReadSequenceHdf5(path);
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (int round = 0; round < 3; ++round) {
        for (int t = k; t < 12; t += 2) {
          const FrameData a = back.Frame(t), b = seq.Frame(t);
          if (!SameBytes(a.rgb, b.rgb) || !SameBytes(a.normals, b.normals)) ++mismatches;
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  CHECK(mismatches == 0);
}

// Converting one lt3d file into another through a source that decodes frames on worker threads
// (as loaders do) must not deadlock on the HDF5 lock.
TEST_CASE("hdf5_write_from_a_source_that_reads_hdf5_on_another_thread", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_convert_threads");
  const Sequence seq = RandomSequence(31, 4, 5, 6, true, 2);
  WriteSequenceHdf5(dir / "a.h5", seq);
  Sequence converted = ReadSequenceHdf5(dir / "a.h5");
  const std::shared_ptr<const FrameSource> original = converted.frames;
  converted.frames = std::make_shared<LambdaFrames>(4, [original](int t) {
    return std::async(std::launch::async, [&] { return original->Load(t); }).get();
  });
  WriteSequenceHdf5(dir / "b.h5", converted);
  const Sequence back = ReadSequenceHdf5(dir / "b.h5");
  for (int t = 0; t < 4; ++t) CHECK(SameBytes(back.Frame(t).normals, seq.Frame(t).normals));
}

// Checks the layout with the HDF5 C API alone, independent of ReadSequenceHdf5.
TEST_CASE("hdf5_sequence_layout_matches_the_documented_schema", "[hdf5]") {
  const fs::path path = test::ScratchDir("hdf5_layout") / "seq.h5";
  const Sequence seq = RandomSequence(2, 4, 6, 8, true, 3);
  WriteSequenceHdf5(path, seq);

  std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);

  const hid_t version_attr = H5Aopen(file, "lt3d_schema_version", H5P_DEFAULT);
  REQUIRE(version_attr >= 0);
  int version = 0;
  REQUIRE(H5Aread(version_attr, H5T_NATIVE_INT, &version) >= 0);
  CHECK(version == 1);
  H5Aclose(version_attr);
  for (const char* name :
       {"kind", "source_format", "name", "units", "pixel_convention", "camera_convention"}) {
    CHECK(H5Aexists(file, name) > 0);
  }

  struct Expected {
    const char* name;
    std::vector<hsize_t> dims;
    H5T_class_t cls;
    size_t size;
    bool is_signed;
    bool frame_chunked;
  };
  const std::vector<Expected> expected = {
      {"/camera/K", {4, 3, 3}, H5T_FLOAT, 8, true, false},
      {"/camera/cam_from_world", {4, 4, 4}, H5T_FLOAT, 8, true, false},
      {"/frames/rgb", {4, 6, 8, 3}, H5T_INTEGER, 1, false, true},
      {"/frames/depth", {4, 6, 8}, H5T_FLOAT, 4, true, true},
      {"/frames/mask", {4, 6, 8}, H5T_INTEGER, 4, true, true},
      {"/frames/normals", {4, 6, 8, 3}, H5T_FLOAT, 4, true, true},
      {"/tracks/xyz", {3, 4, 3}, H5T_FLOAT, 4, true, false},
      {"/tracks/uv", {3, 4, 2}, H5T_FLOAT, 4, true, false},
      {"/tracks/occluded", {3, 4}, H5T_INTEGER, 1, false, false},
      {"/tracks/valid", {3, 4}, H5T_INTEGER, 1, false, false},
      {"/tracks/query_frame", {3}, H5T_INTEGER, 4, true, false},
      {"/tracks/query_xyz", {3, 3}, H5T_FLOAT, 4, true, false},
      {"/tracks/query_uv", {3, 2}, H5T_FLOAT, 4, true, false},
  };
  for (const Expected& e : expected) {
    INFO(e.name);
    const hid_t ds = H5Dopen2(file, e.name, H5P_DEFAULT);
    REQUIRE(ds >= 0);
    const hid_t type = H5Dget_type(ds);
    CHECK(H5Tget_class(type) == e.cls);
    CHECK(H5Tget_size(type) == e.size);
    if (e.cls == H5T_INTEGER) CHECK((H5Tget_sign(type) == H5T_SGN_2) == e.is_signed);
    CHECK(H5Tget_order(type) == H5T_ORDER_LE);
    H5Tclose(type);

    const hid_t space = H5Dget_space(ds);
    std::vector<hsize_t> dims(H5Sget_simple_extent_ndims(space));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    CHECK(dims == e.dims);
    H5Sclose(space);

    if (e.frame_chunked) {
      const hid_t dcpl = H5Dget_create_plist(ds);
      REQUIRE(H5Pget_layout(dcpl) == H5D_CHUNKED);
      std::vector<hsize_t> chunk(dims.size());
      REQUIRE(H5Pget_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) ==
              static_cast<int>(dims.size()));
      std::vector<hsize_t> one_frame = dims;
      one_frame[0] = 1;
      CHECK(chunk == one_frame);
      bool deflate = false, shuffle = false;
      for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
        unsigned flags = 0;
        size_t num_values = 1;
        unsigned values[1] = {0};
        char filter_name[64];
        unsigned config = 0;
        const H5Z_filter_t filter = H5Pget_filter2(dcpl,
                                                   static_cast<unsigned>(i),
                                                   &flags,
                                                   &num_values,
                                                   values,
                                                   sizeof(filter_name),
                                                   filter_name,
                                                   &config);
        if (filter == H5Z_FILTER_DEFLATE) {
          deflate = true;
          CHECK(values[0] == 4);
        }
        if (filter == H5Z_FILTER_SHUFFLE) shuffle = true;
      }
      CHECK(deflate);
      CHECK(shuffle);
      H5Pclose(dcpl);
    }
    H5Dclose(ds);
  }

  const hid_t camera = H5Gopen2(file, "/camera", H5P_DEFAULT);
  REQUIRE(camera >= 0);
  for (const auto& [name, value] :
       std::vector<std::pair<const char*, int>>{{"width", 8}, {"height", 6}}) {
    const hid_t attr = H5Aopen(camera, name, H5P_DEFAULT);
    REQUIRE(attr >= 0);
    int v = 0;
    H5Aread(attr, H5T_NATIVE_INT, &v);
    CHECK(v == value);
    H5Aclose(attr);
  }
  H5Gclose(camera);

  // K is stored row-major, as numpy reads it: K[0] = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
  const hid_t k = H5Dopen2(file, "/camera/K", H5P_DEFAULT);
  std::vector<double> K(4 * 9);
  REQUIRE(H5Dread(k, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, K.data()) >= 0);
  H5Dclose(k);
  CHECK(K[0] == seq.cameras[0].intrinsics.fx);
  CHECK(K[2] == seq.cameras[0].intrinsics.cx);
  CHECK(K[5] == seq.cameras[0].intrinsics.cy);
  CHECK(K[8] == 1.0);

  CHECK(H5Fclose(file) >= 0);
}

TEST_CASE("hdf5_readers_reject_damaged_and_foreign_files_with_a_format_error", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_damaged");
  const Sequence seq = RandomSequence(4, 6, 8, 8, false, 5);
  WriteSequenceHdf5(dir / "seq.h5", seq);
  const std::string bytes = ReadFileBytes(dir / "seq.h5");

  for (const size_t keep :
       {size_t{0}, size_t{7}, size_t{600}, bytes.size() / 2, bytes.size() - 100}) {
    INFO("truncated to " << keep << " bytes");
    const fs::path cut = dir / "cut.h5";
    WriteFileAtomic(cut, bytes.substr(0, keep));
    const std::string msg = ErrorMessage<FormatError>([&] {
      const Sequence s = ReadSequenceHdf5(cut);
      for (int t = 0; t < s.NumFrames(); ++t) s.Frame(t);
    });
    CHECK_THAT(msg, Catch::Contains("cut.h5"));
    CHECK_FALSE(IsLt3dHdf5(cut));
  }

  WriteFileAtomic(dir / "text.h5", "just some text\n");
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "text.h5"); }),
             Catch::Contains("text.h5") && Catch::Contains("not an HDF5 file"));
  CHECK_THROWS_AS(ReadSequenceHdf5(dir / "absent.h5"), IoError);
}

TEST_CASE("hdf5_readers_name_a_missing_or_misshapen_dataset", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_schema_errors");
  const Sequence seq = RandomSequence(9, 5, 4, 4, false, 3);

  WriteSequenceHdf5(dir / "a.h5", seq);
  EditFile(dir / "a.h5",
           [](hid_t file) { REQUIRE(H5Ldelete(file, "/tracks/uv", H5P_DEFAULT) >= 0); });
  CHECK_THAT(
      ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "a.h5"); }),
      Catch::Contains("a.h5") && Catch::Contains("/tracks/uv") && Catch::Contains("missing"));

  WriteSequenceHdf5(dir / "b.h5", seq);
  EditFile(dir / "b.h5", [](hid_t file) {
    REQUIRE(H5Ldelete(file, "/camera/cam_from_world", H5P_DEFAULT) >= 0);
    const hsize_t dims[3] = {5, 3, 4};
    const hid_t space = H5Screate_simple(3, dims, nullptr);
    const hid_t ds = H5Dcreate2(file,
                                "/camera/cam_from_world",
                                H5T_IEEE_F64LE,
                                space,
                                H5P_DEFAULT,
                                H5P_DEFAULT,
                                H5P_DEFAULT);
    REQUIRE(ds >= 0);
    H5Dclose(ds);
    H5Sclose(space);
  });
  CHECK(ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "b.h5"); }) ==
        (dir / "b.h5").string() +
            ": /camera/cam_from_world has shape (5, 3, 4), expected (T, 4, 4) with T = 5");

  WriteSequenceHdf5(dir / "c.h5", seq);
  EditFile(dir / "c.h5", [](hid_t file) {
    REQUIRE(H5Ldelete(file, "/tracks/occluded", H5P_DEFAULT) >= 0);
    const hsize_t dims[2] = {3, 4};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t ds = H5Dcreate2(
        file, "/tracks/occluded", H5T_STD_U8LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(ds >= 0);
    H5Dclose(ds);
    H5Sclose(space);
  });
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "c.h5"); }),
             Catch::Contains("/tracks/occluded has shape (3, 4), expected (N, T) with") &&
                 Catch::Contains("T = 5"));

  WriteSequenceHdf5(dir / "d.h5", seq);
  EditFile(dir / "d.h5", [](hid_t file) {
    const hid_t attr = H5Aopen(file, "lt3d_schema_version", H5P_DEFAULT);
    const int newer = kHdf5SchemaVersion + 1;
    REQUIRE(H5Awrite(attr, H5T_NATIVE_INT, &newer) >= 0);
    H5Aclose(attr);
  });
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "d.h5"); }),
             Catch::Contains("d.h5") && Catch::Contains("lt3d_schema_version is 2"));

  WriteSequenceHdf5(dir / "e.h5", seq);
  EditFile(dir / "e.h5",
           [](hid_t file) { REQUIRE(H5Ldelete(file, "/frames/rgb", H5P_DEFAULT) >= 0); });
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadSequenceHdf5(dir / "e.h5"); }),
             Catch::Contains("/frames/rgb") && Catch::Contains("(T, H, W, 3)"));
}

// What h5py writes for numpy defaults: float64 arrays and bools as an int8 enum FALSE/TRUE.
TEST_CASE("hdf5_readers_convert_other_numeric_dtypes_and_numpy_bools", "[hdf5]") {
  const fs::path path = test::ScratchDir("hdf5_numpy_dtypes") / "seq.h5";
  const Sequence seq = RandomSequence(17, 3, 4, 5, false, 4);
  WriteSequenceHdf5(path, seq);
  const TrackSet& gt = *seq.gt;
  EditFile(path, [&](hid_t file) {
    REQUIRE(H5Ldelete(file, "/tracks/occluded", H5P_DEFAULT) >= 0);
    REQUIRE(H5Ldelete(file, "/tracks/xyz", H5P_DEFAULT) >= 0);
    const hid_t bool_type = H5Tenum_create(H5T_NATIVE_INT8);
    int8_t value = 0;
    H5Tenum_insert(bool_type, "FALSE", &value);
    value = 1;
    H5Tenum_insert(bool_type, "TRUE", &value);
    const hsize_t nt[2] = {4, 3}, nt3[3] = {4, 3, 3};
    const hid_t nt_space = H5Screate_simple(2, nt, nullptr),
                nt3_space = H5Screate_simple(3, nt3, nullptr);
    const hid_t occluded = H5Dcreate2(
        file, "/tracks/occluded", bool_type, nt_space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const std::vector<int8_t> occluded_values(gt.occluded.begin(), gt.occluded.end());
    REQUIRE(H5Dwrite(occluded, bool_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, occluded_values.data()) >=
            0);
    const hid_t xyz = H5Dcreate2(
        file, "/tracks/xyz", H5T_IEEE_F64LE, nt3_space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const std::vector<double> xyz_values(gt.xyz.begin(), gt.xyz.end());
    REQUIRE(H5Dwrite(xyz, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xyz_values.data()) >=
            0);
    H5Dclose(xyz);
    H5Dclose(occluded);
    H5Sclose(nt3_space);
    H5Sclose(nt_space);
    H5Tclose(bool_type);
  });
  const TrackSet back = ReadTrackSetHdf5(path);
  CHECK(back.occluded == gt.occluded);
  CHECK(back.xyz == gt.xyz);

  // Frames as h5py writes them: float64 depth, contiguous (read by hyperslab with conversion),
  // and rgb with gzip but no shuffle (decoded from raw chunks).
  EditFile(path, [&](hid_t file) {
    REQUIRE(H5Ldelete(file, "/frames/depth", H5P_DEFAULT) >= 0);
    REQUIRE(H5Ldelete(file, "/frames/rgb", H5P_DEFAULT) >= 0);
    const hsize_t depth_dims[3] = {3, 4, 5}, rgb_dims[4] = {3, 4, 5, 3},
                  rgb_chunk[4] = {1, 4, 5, 3};
    std::vector<double> depth_values;
    std::vector<uint8_t> rgb_values;
    for (int t = 0; t < 3; ++t) {
      const FrameData f = seq.Frame(t);
      depth_values.insert(depth_values.end(), f.depth.begin<float>(), f.depth.end<float>());
      rgb_values.insert(rgb_values.end(), f.rgb.data, f.rgb.data + f.rgb.total() * 3);
    }
    const hid_t depth_space = H5Screate_simple(3, depth_dims, nullptr);
    const hid_t depth = H5Dcreate2(
        file, "/frames/depth", H5T_IEEE_F64LE, depth_space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(H5Dwrite(
                depth, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, depth_values.data()) >= 0);
    const hid_t rgb_space = H5Screate_simple(4, rgb_dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 4, rgb_chunk);
    H5Pset_deflate(dcpl, 4);
    const hid_t rgb =
        H5Dcreate2(file, "/frames/rgb", H5T_STD_U8LE, rgb_space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    REQUIRE(H5Dwrite(rgb, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, rgb_values.data()) >= 0);
    H5Dclose(rgb);
    H5Pclose(dcpl);
    H5Sclose(rgb_space);
    H5Dclose(depth);
    H5Sclose(depth_space);
  });
  {
    // Scoped: the reader keeps the file open, which would block the next edit.
    const Sequence frames_back = ReadSequenceHdf5(path);
    for (int t = 0; t < 3; ++t) {
      CHECK(SameBytes(frames_back.Frame(t).depth, seq.Frame(t).depth));
      CHECK(SameBytes(frames_back.Frame(t).rgb, seq.Frame(t).rgb));
    }
  }

  // A string dataset is not a track array.
  EditFile(path, [](hid_t file) {
    REQUIRE(H5Ldelete(file, "/tracks/valid", H5P_DEFAULT) >= 0);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 8);
    const hsize_t dims[2] = {4, 3};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t ds =
        H5Dcreate2(file, "/tracks/valid", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(ds >= 0);
    H5Dclose(ds);
    H5Sclose(space);
    H5Tclose(type);
  });
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadTrackSetHdf5(path); }),
             Catch::Contains("/tracks/valid does not hold numbers"));
}

TEST_CASE("hdf5_interrupted_write_leaves_no_output", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_interrupted");
  const Sequence seq = RandomSequence(12, 8, 5, 5, false, 2);
  Sequence failing = seq;
  failing.frames = std::make_shared<LambdaFrames>(8, [&](int t) {
    if (t == 5) throw IoError("frame 5 cannot be decoded");
    return seq.Frame(t);
  });
  CHECK_THROWS_WITH(WriteSequenceHdf5(dir / "seq.h5", failing), "frame 5 cannot be decoded");
  CHECK(fs::is_empty(dir));

  // A frame of the wrong size is reported and also leaves nothing behind.
  Sequence wrong = seq;
  wrong.frames = std::make_shared<LambdaFrames>(8, [&](int t) {
    FrameData f = seq.Frame(t);
    if (t == 2) f.depth = cv::Mat(3, 3, CV_32FC1, cv::Scalar(1));
    return f;
  });
  CHECK_THAT(ErrorMessage<InvalidArgument>([&] { WriteSequenceHdf5(dir / "seq.h5", wrong); }),
             Catch::Contains("frame 2") && Catch::Contains("depth"));
  CHECK(fs::is_empty(dir));

  // A failed rewrite keeps the previous file intact.
  WriteSequenceHdf5(dir / "seq.h5", seq);
  CHECK_THROWS(WriteSequenceHdf5(dir / "seq.h5", failing));
  CHECK(ReadSequenceHdf5(dir / "seq.h5").NumFrames() == 8);
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);
}

TEST_CASE("ReadSequenceHdf5 rejects a zero focal length and a non-finite pose naming the dataset") {
  // Found with tests/bad_input_test.cc: the reader did not validate the cameras, so both loaded.
  const auto dir = test::ScratchDir("hdf5_bad_camera");
  Sequence seq;
  seq.name = "bad_camera";
  seq.source_format = "synth";
  seq.width = 4;
  seq.height = 3;
  Camera camera;
  camera.intrinsics.fx = camera.intrinsics.fy = 2;
  camera.intrinsics.cx = 1.5;
  camera.intrinsics.cy = 1;
  camera.intrinsics.width = 4;
  camera.intrinsics.height = 3;
  seq.cameras = {camera};
  FrameData frame;
  frame.rgb = cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  seq.frames = std::make_shared<InMemoryFrames>(std::vector<FrameData>{frame});
  const auto path = dir / "bad_camera.h5";
  WriteSequenceHdf5(path, seq);
  REQUIRE_NOTHROW(ReadSequenceHdf5(path));
  auto edit = [&](const char* dataset, size_t size, size_t index, double value) {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t set = H5Dopen2(file, dataset, H5P_DEFAULT);
    std::vector<double> values(size);
    H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    values[index] = value;
    H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(set);
    H5Fclose(file);
  };
  edit("/camera/K", 9, 0, 0.0);  // fx = 0
  CHECK_THROWS_WITH(ReadSequenceHdf5(path), Catch::Contains("/camera/K of frame 0: focal lengths"));
  edit("/camera/K", 9, 0, 2.0);
  edit("/camera/cam_from_world", 16, 3, std::nan(""));  // translation x
  CHECK_THROWS_WITH(ReadSequenceHdf5(path), Catch::Contains("/camera/cam_from_world of frame 0 is not finite"));
}

// A prediction of `n` random tracks over `t` frames by method "m".
Prediction RandomPrediction(unsigned seed, int n, int t) {
  std::mt19937 rng(seed);
  Prediction pred;
  pred.tracks = RandomTracks(rng, n, t);
  pred.method = "m";
  return pred;
}

// Byte offsets of the object headers in the first global heap collection of `bytes` (the
// collection holding the root string attributes), free-space object last. Assumes 8-byte
// lengths and a little-endian host, as every file the lt3d writer makes on x86.
std::vector<size_t> HeapObjectOffsets(const std::string& bytes) {
  const size_t begin = bytes.find(std::string("GCOL\x01", 5));
  REQUIRE(begin != std::string::npos);
  uint64_t collection_size = 0;
  std::memcpy(&collection_size, bytes.data() + begin + 8, 8);
  std::vector<size_t> offsets;
  for (size_t pos = begin + 16; pos + 16 <= begin + collection_size;) {
    offsets.push_back(pos);
    uint16_t index = 0;
    uint64_t object_size = 0;
    std::memcpy(&index, bytes.data() + pos, 2);
    std::memcpy(&object_size, bytes.data() + pos + 8, 8);
    if (index == 0) break;
    pos += 16 + (object_size + 7) / 8 * 8;
  }
  return offsets;
}

// Found by fuzzing the prediction reader: the collection holding the root string attributes is
// zeroed from its last string on, so its free-space object has size 0 and libhdf5 1.10 looped
// forever inside H5Aread. The core tests run under a CTest TIMEOUT, so a hang fails them.
TEST_CASE("hdf5_reader_fails_on_the_fuzzed_heap_collection_libhdf5_loops_on", "[hdf5]") {
  const fs::path input =
      fs::path(LT3D_SOURCE_DIR) / "core" / "testdata" / "hdf5_heap_free_space_of_size_0.h5";
  REQUIRE(fs::exists(input));
  CHECK_THAT(ErrorMessage<FormatError>([&] { ReadPredictionHdf5(input); }),
             Catch::Contains(input.string()) && Catch::Contains("root attribute kind") &&
                 Catch::Contains("damaged"));
}

TEST_CASE("hdf5_readers_refuse_heap_collections_whose_walk_would_not_end", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_heap");
  WritePredictionHdf5(dir / "good.h5", RandomPrediction(5, 4, 3), "video");
  const std::string bytes = ReadFileBytes(dir / "good.h5");
  const std::vector<size_t> objects = HeapObjectOffsets(bytes);
  REQUIRE(objects.size() >= 2);

  // The free-space object's header zeroed: a step of 0 bytes.
  std::string damaged = bytes;
  std::memset(&damaged[objects.back()], 0, 16);
  WriteFileAtomic(dir / "free_space_0.h5", damaged);
  // The first string's size set so that header + padded size wraps around to 0.
  damaged = bytes;
  const uint64_t wraps = ~uint64_t{0} - 15;
  std::memcpy(&damaged[objects.front() + 8], &wraps, 8);
  WriteFileAtomic(dir / "object_wraps.h5", damaged);
  // The first string's size reaching past the end of the collection.
  damaged = bytes;
  const uint64_t past_end = 1 << 20;
  std::memcpy(&damaged[objects.front() + 8], &past_end, 8);
  WriteFileAtomic(dir / "object_past_end.h5", damaged);

  for (const char* name : {"free_space_0.h5", "object_wraps.h5", "object_past_end.h5"}) {
    INFO(name);
    const fs::path path = dir / name;
    CHECK_THAT(ErrorMessage<FormatError>([&] { ReadPredictionHdf5(path); }),
               Catch::Contains(path.string()) && Catch::Contains("damaged"));
    CHECK_THAT(ErrorMessage<FormatError>([&] { ReadHdf5Header(path); }),
               Catch::Contains(path.string()));
  }
  CHECK(ReadPredictionHdf5(dir / "good.h5").method == "m");
}

// The checks must not refuse what libhdf5 writes: a collection larger than the 4 KiB libhdf5
// reads first, and files with 4-byte lengths or addresses or the newest superblock.
TEST_CASE("hdf5_read_driver_reads_large_collections_and_other_superblocks", "[hdf5]") {
  const fs::path dir = test::ScratchDir("hdf5_driver");
  std::string long_name(20000, 'v');
  for (size_t i = 0; i < long_name.size(); i += 7) long_name[i] = 'a' + i % 26;
  WritePredictionHdf5(dir / "long_name.h5", RandomPrediction(6, 2, 2), long_name);
  std::string video;
  ReadPredictionHdf5(dir / "long_name.h5", &video);
  CHECK(video == long_name);

  struct Layout {
    size_t sizeof_addr, sizeof_size;
    H5F_libver_t low;
  };
  for (const Layout& layout : {Layout{8, 8, H5F_LIBVER_EARLIEST},
                               Layout{8, 4, H5F_LIBVER_EARLIEST},
                               Layout{4, 4, H5F_LIBVER_EARLIEST},
                               Layout{8, 4, H5F_LIBVER_LATEST}}) {
    INFO("sizes " << layout.sizeof_addr << "/" << layout.sizeof_size << ", libver " << layout.low);
    const fs::path path = dir / "layout.h5";
    {
      std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
      const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE), fapl = H5Pcreate(H5P_FILE_ACCESS);
      REQUIRE(H5Pset_sizes(fcpl, layout.sizeof_addr, layout.sizeof_size) >= 0);
      REQUIRE(H5Pset_libver_bounds(fapl, layout.low, H5F_LIBVER_LATEST) >= 0);
      const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl);
      REQUIRE(file >= 0);
      const hid_t scalar = H5Screate(H5S_SCALAR), text = H5Tcopy(H5T_C_S1);
      H5Tset_size(text, H5T_VARIABLE);
      const int version = 1;
      const hid_t v =
          H5Acreate2(file, "lt3d_schema_version", H5T_STD_I32LE, scalar, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(v, H5T_NATIVE_INT, &version);
      H5Aclose(v);
      for (const auto& [name, value] :
           {std::pair<const char*, const char*>{"kind", "prediction"}, {"name", "a video"}}) {
        const hid_t a = H5Acreate2(file, name, text, scalar, H5P_DEFAULT, H5P_DEFAULT);
        REQUIRE(H5Awrite(a, text, &value) >= 0);
        H5Aclose(a);
      }
      H5Tclose(text);
      H5Sclose(scalar);
      REQUIRE(H5Fclose(file) >= 0);
      H5Pclose(fcpl);
      H5Pclose(fapl);
    }
    const Hdf5Header header = ReadHdf5Header(path);
    CHECK(header.kind == "prediction");
    CHECK(header.name == "a video");
  }
}

}  // namespace
}  // namespace lt3d
