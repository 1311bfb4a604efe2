#include "loaders/flyingthings.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/flo.h"
#include "core/image_io.h"
#include "core/npy.h"
#include "core/pfm.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "synth/write_flyingthings.h"
#include "tests/round_trip_checks.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

fs::path RealDir() { return test::SharedDir() / "data" / "real" / "flyingthings_like_raft3d"; }

template <typename E, typename Fn>
std::string ErrorOf(Fn&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  FAIL("expected an exception of the requested type");
  return "";
}

void Truncate(const fs::path& path, size_t keep) {
  const std::string bytes = ReadFileBytes(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(keep));
}

// A hand-made release scene (S = "TRAIN/A/0000", frames 0006 and 0007) of size w x h with
// disparity d(u, v) = 25 + u + v, change 0.5, flow (1, -2): every value is known in closed form.
void WriteTinyRelease(const fs::path& root, int w, int h, bool flo) {
  const std::string S = "TRAIN/A/0000";
  for (const char* stem : {"0006", "0007"}) {
    cv::Mat d(h, w, CV_32FC1);
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) d.at<float>(v, u) = 25.f + u + v;
    }
    fs::create_directories(root / "disparity" / S / "left");
    WritePfm(root / "disparity" / S / "left" / (std::string(stem) + ".pfm"), d);
  }
  fs::create_directories(root / "disparity_change" / S / "into_future" / "left");
  WritePfm(root / "disparity_change" / S / "into_future" / "left" / "0006.pfm",
           cv::Mat(h, w, CV_32FC1, cv::Scalar(0.5)));
  const fs::path flow_dir = root / "optical_flow" / S / "into_future" / "left";
  fs::create_directories(flow_dir);
  if (flo) {
    WriteFlo(flow_dir / "OpticalFlowIntoFuture_0006_L.flo",
             cv::Mat(h, w, CV_32FC2, cv::Scalar(1, -2)));
  } else {
    WritePfm(flow_dir / "OpticalFlowIntoFuture_0006_L.pfm",
             cv::Mat(h, w, CV_32FC3, cv::Scalar(1, -2, 0)));
  }
}

TEST_CASE("flyingthings_real_pfm_disparity") {
  const fs::path path = RealDir() / "disp1.pfm";
  const cv::Mat disp = ReadPfm(path);
  REQUIRE(disp.type() == CV_32FC1);
  REQUIRE(disp.cols == 960);
  REQUIRE(disp.rows == 540);
  double lo, hi;
  cv::minMaxLoc(disp, &lo, &hi);
  // Measured on this file (python struct over the raw floats): min 1.1326028, max 108.917397.
  CHECK(lo == Approx(1.1326028).epsilon(1e-6));
  CHECK(hi == Approx(108.917397).epsilon(1e-6));

  // PFM rows are stored bottom-to-top: the first row read must be the last row in the file.
  const std::string bytes = ReadFileBytes(path);
  const size_t header = std::string("Pf \n960 540 \n-1.0\n").size();
  REQUIRE(bytes.compare(0, header, "Pf \n960 540 \n-1.0\n") == 0);
  REQUIRE(bytes.size() == header + 960 * 540 * 4);
  std::vector<float> last_stored(960), first_stored(960);
  std::memcpy(last_stored.data(), bytes.data() + header + 539 * 960 * 4, 960 * 4);
  std::memcpy(first_stored.data(), bytes.data() + header, 960 * 4);
  for (int u = 0; u < 960; ++u) {
    REQUIRE(disp.at<float>(0, u) == last_stored[u]);
    REQUIRE(disp.at<float>(539, u) == first_stored[u]);
  }
  // The image's top (far) has small disparities, its bottom (the near ground) large ones.
  CHECK(cv::mean(disp.row(0))[0] == Approx(6.4407).epsilon(1e-4));
  CHECK(cv::mean(disp.row(539))[0] == Approx(37.8224).epsilon(1e-4));

  // Back-projected with f = 1050, b = 1: a plausible cloud, z from 9.64 m to 927 m (measured).
  const cv::Mat xyz = FlyingThingsBackProject(disp);
  std::vector<cv::Mat> c;
  cv::split(xyz, c);
  REQUIRE(cv::checkRange(xyz));
  cv::minMaxLoc(c[2], &lo, &hi);
  CHECK(lo == Approx(9.6403).epsilon(1e-4));
  CHECK(hi == Approx(927.068).epsilon(1e-4));
  const cv::Vec3f p = xyz.at<cv::Vec3f>(539, 0);
  const float d = disp.at<float>(539, 0);
  CHECK(p[2] == Approx(1050.0 / d));
  CHECK(p[0] == Approx((0 - 479.5) / d));
  CHECK(p[1] == Approx((539 - 269.5) / d));
  CHECK(p[0] < 0);  // left half of the image: x < 0
  CHECK(p[1] > 0);  // bottom half: y > 0 (y down)

  const cv::Mat rgb = ReadImage8(RealDir() / "image1.png");
  CHECK(rgb.size() == disp.size());
  const cv::Mat disp2 = ReadPfm(RealDir() / "disp2.pfm");
  cv::minMaxLoc(disp2, &lo, &hi);
  CHECK(lo == Approx(1.1367366).epsilon(1e-6));
  CHECK(hi == Approx(105.120346).epsilon(1e-6));
}

TEST_CASE("flyingthings_real_disparity_to_pair_keeps_35m") {
  const cv::Mat disp = ReadPfm(RealDir() / "disp1.pfm");
  const cv::Mat rgb = ReadImage8(RealDir() / "image1.png");
  const cv::Mat zero1(disp.size(), CV_32FC1, cv::Scalar(0));
  const cv::Mat zero2(disp.size(), CV_32FC2, cv::Scalar(0, 0));
  const SceneFlowPair pair =
      FlyingThingsFrameToPair("real", disp, zero1, zero2, cv::Mat(), rgb, rgb, 35.0);
  // With no motion pc2 = pc1 and every kept point is nearer than 35 m.
  int expected = 0;
  for (int v = 0; v < disp.rows; ++v) {
    for (int u = 0; u < disp.cols; ++u) expected += 1050.0 / disp.at<float>(v, u) < 35.0 ? 1 : 0;
  }
  REQUIRE(pair.pc1.rows() == expected);
  CHECK(expected > 50000);
  CHECK(pair.pc1.col(2).maxCoeff() < 35.f);
  CHECK(pair.pc1.col(2).minCoeff() == Approx(9.6403).epsilon(1e-4));
  CHECK((pair.pc2 - pair.pc1).cwiseAbs().maxCoeff() == 0.f);
  CHECK(pair.flow.cwiseAbs().maxCoeff() == 0.f);
  CHECK(pair.rgb1.rows() == expected);
  CHECK(pair.rgb1.maxCoeff() <= 1.f);
  CHECK(pair.intrinsics.fx == 1050.0);
  CHECK(pair.intrinsics.cx == 479.5);
}

TEST_CASE("flyingthings_camera_data_parse") {
  const std::string text =
      "Frame 6\n"
      "L 1 0 0 0.5 0 1 0 0 0 0 1 0 0 0 0 1\n"
      "R 1 0 0 1.5 0 1 0 0 0 0 1 0 0 0 0 1\n"
      "\n"
      "Frame 7\n"
      "L 1 0 0 0.5 0 1 0 0 0 0 1 2 0 0 0 1\n"
      "R 1 0 0 1.5 0 1 0 0 0 0 1 2 0 0 0 1\n";
  const auto frames = ParseFlyingThingsCameraData(text, "camera_data.txt");
  REQUIRE(frames.size() == 2);
  const FlyingThingsCameraFrame& f = frames.at(6);
  // Blender identity rotation -> OpenCV diag(1, -1, -1): a point 3 m in front (OpenCV z = 3) lies
  // at world z = -3 (Blender cameras look along -z).
  const Eigen::Vector3d x_in_world = f.world_from_left * Eigen::Vector3d(0, 1, 3);
  CHECK(x_in_world.isApprox(Eigen::Vector3d(0.5, -1, -3)));
  CHECK((f.world_from_right.translation - f.world_from_left.translation)
            .isApprox(Eigen::Vector3d(1, 0, 0)));
  CHECK(frames.at(7).world_from_left.translation.z() == 2.0);

  CHECK_THAT(
      ErrorOf<FormatError>([] { ParseFlyingThingsCameraData("Frame 6\nL 1 0 0\n", "cam.txt"); }),
      Contains("cam.txt: line 2") && Contains("16 numbers"));
  CHECK_THAT(
      ErrorOf<FormatError>([] {
        ParseFlyingThingsCameraData(
            "Frame 6\nL 2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\nR 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n",
            "cam.txt");
      }),
      Contains("not a rigid transform"));
  CHECK_THAT(ErrorOf<FormatError>([] { ParseFlyingThingsCameraData("Frame 6\nX 1\n", "cam.txt"); }),
             Contains("expected 'L'"));
  CHECK_THAT(ErrorOf<FormatError>([] { ParseFlyingThingsCameraData("Frame 6\n", "cam.txt"); }),
             Contains("ends inside Frame 6"));
}

TEST_CASE("flyingthings_release_hand_made_pair") {
  const int w = 12, h = 8;
  int expected = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) expected += u + v > 5 ? 1 : 0;
  }
  for (bool flo : {false, true}) {
    const fs::path root = test::ScratchDir(flo ? "ft_tiny_flo" : "ft_tiny_pfm");
    WriteTinyRelease(root, w, h, flo);
    const std::vector<SceneFlowPair> pairs = LoadFlyingThingsPairs(root);
    REQUIRE(pairs.size() == 1);  // 0007 has no next frame
    const SceneFlowPair& pair = pairs[0];
    CHECK(pair.name == "TRAIN/A/0000/0006");
    // z < 35 m in both clouds keeps d > 30 (and d + 0.5 > 30): the pixels with u + v > 5.
    REQUIRE(pair.pc1.rows() == expected);
    // Row-major pixel order.
    int i = 0;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const double d = 25.0 + u + v;
        if (!(d > 30.0)) continue;
        CHECK(pair.pc1(i, 0) == Approx((u - 479.5) / d));
        CHECK(pair.pc1(i, 1) == Approx((v - 269.5) / d));
        CHECK(pair.pc1(i, 2) == Approx(1050.0 / d));
        CHECK(pair.pc2(i, 0) == Approx((u + 1 - 479.5) / (d + 0.5)));
        CHECK(pair.pc2(i, 1) == Approx((v - 2 - 269.5) / (d + 0.5)));
        CHECK(pair.pc2(i, 2) == Approx(1050.0 / (d + 0.5)));
        ++i;
      }
    }
    CHECK((pair.flow - (pair.pc2 - pair.pc1)).cwiseAbs().maxCoeff() == 0.f);
  }

  // Occlusion maps (subset-release folder names): non-zero pixels are dropped.
  const fs::path root = test::ScratchDir("ft_tiny_occ");
  WriteTinyRelease(root, w, h, false);
  cv::Mat disp_occ(h, w, CV_8UC1, cv::Scalar(0)), flow_occ(h, w, CV_8UC1, cv::Scalar(0));
  disp_occ.at<uint8_t>(h - 1, w - 1) = 255;
  flow_occ.at<uint8_t>(h - 1, w - 2) = 1;
  fs::create_directories(root / "disparity_occlusions/TRAIN/A/0000/left");
  fs::create_directories(root / "flow_occlusions/TRAIN/A/0000/into_future/left");
  WriteImage8(root / "disparity_occlusions/TRAIN/A/0000/left/0006.png", disp_occ);
  WriteImage8(root / "flow_occlusions/TRAIN/A/0000/into_future/left/0006.png", flow_occ);
  const std::vector<SceneFlowPair> with_occ = LoadFlyingThingsPairs(root);
  REQUIRE(with_occ.size() == 1);
  CHECK(with_occ[0].pc1.rows() == expected - 2);

  // Split filter and sampling.
  FlyingThingsOptions test_split;
  test_split.split = "val";  // = TEST: no such scene here
  CHECK_THAT(ErrorOf<IoError>([&] { LoadFlyingThingsPairs(root, test_split); }),
             Contains("no frame pair found"));
  FlyingThingsOptions sampled;
  sampled.split = "train";
  sampled.n_points = 5;
  sampled.resample_pc2 = false;
  const SceneFlowPair s = LoadFlyingThingsPairs(root, sampled).at(0);
  REQUIRE(s.pc1.rows() == 5);
  CHECK((s.pc2 - s.pc1 - s.flow).cwiseAbs().maxCoeff() < 1e-6f);
}

TEST_CASE("flyingthings_subset_layout") {
  // The FlyingThings3D subset HPLFlowNet preprocesses: {train,val}/<map>/left[/into_future]/<id>.
  const fs::path root = test::ScratchDir("ft_subset");
  const int w = 6, h = 4;
  cv::Mat d(h, w, CV_32FC1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) d.at<float>(v, u) = 40.f + u;
  }
  for (const char* split : {"train", "val"}) {
    const fs::path s = root / split;
    for (const char* sub : {"disparity/left",
                            "disparity_change/left/into_future",
                            "flow/left/into_future",
                            "flow_occlusions/left/into_future"}) {
      fs::create_directories(s / sub);
    }
    for (const char* id : {"0000000", "0000001"}) {
      WritePfm(s / "disparity/left" / (std::string(id) + ".pfm"), d);
      WritePfm(s / "disparity_change/left/into_future" / (std::string(id) + ".pfm"),
               cv::Mat(h, w, CV_32FC1, cv::Scalar(-1)));
      WriteFlo(s / "flow/left/into_future" / (std::string(id) + ".flo"),
               cv::Mat(h, w, CV_32FC2, cv::Scalar(2, 0.5)));
    }
    cv::Mat occ(h, w, CV_8UC1, cv::Scalar(0));
    occ.row(0).setTo(255);
    WriteImage8(s / "flow_occlusions/left/into_future/0000001.png", occ);
  }
  const std::vector<SceneFlowPair> all = LoadFlyingThingsPairs(root);
  REQUIRE(all.size() == 4);
  CHECK(all[0].name == "train/0000000");
  CHECK(all[3].name == "val/0000001");
  REQUIRE(all[0].pc1.rows() == w * h);
  CHECK(all[1].pc1.rows() == w * (h - 1));  // the occluded top row is dropped
  const SceneFlowPair& p = all[0];
  CHECK(p.pc1(7, 0) == Approx((1 - 479.5) / 41.0));  // pixel (1, 1): d = 41
  CHECK(p.pc1(7, 1) == Approx((1 - 269.5) / 41.0));
  CHECK(p.pc2(7, 0) == Approx((3 - 479.5) / 40.0));  // (u + 2, v + 0.5), d + change = 40
  CHECK(p.pc2(7, 1) == Approx((1.5 - 269.5) / 40.0));
  CHECK(p.pc2(7, 2) == Approx(1050.0 / 40.0));
  FlyingThingsOptions val;
  val.split = "val";
  REQUIRE(LoadFlyingThingsPairs(root, val).size() == 2);
  CHECK(LoadFlyingThingsPairs(root / "val").at(0).name == "0000000");
  fs::remove(root / "val/flow/left/into_future/0000000.flo");
  CHECK_THAT(ErrorOf<IoError>([&] { LoadFlyingThingsPairs(root, val); }),
             Contains("missing") && Contains("0000000.flo"));
}

TEST_CASE("flyingthings_release_corrupt_files") {
  const fs::path root = test::ScratchDir("ft_corrupt");
  WriteTinyRelease(root, 12, 8, false);
  const fs::path change = root / "disparity_change/TRAIN/A/0000/into_future/left/0006.pfm";
  Truncate(change, 40);
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsPairs(root); }), Contains(change.string()));
  fs::remove(change);
  CHECK_THAT(ErrorOf<IoError>([&] { LoadFlyingThingsPairs(root); }),
             Contains("missing") && Contains(change.string()));
  WritePfm(change, cv::Mat(8, 12, CV_32FC3, cv::Scalar(0, 0, 0)));
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsPairs(root); }), Contains("1-channel"));
  WritePfm(change, cv::Mat(4, 12, CV_32FC1, cv::Scalar(0)));
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsPairs(root); }), Contains("size 12x4"));
  WritePfm(change, cv::Mat(8, 12, CV_32FC1, cv::Scalar(0)));
  const fs::path camera = root / "camera_data/TRAIN/A/0000/camera_data.txt";
  fs::create_directories(camera.parent_path());
  WriteFileAtomic(camera, "Frame 6\nL 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\nR 1 0 0");
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsPairs(root); }), Contains(camera.string()));
  WriteFileAtomic(
      camera, "Frame 6\nL 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\nR 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsPairs(root); }),
             Contains("no 'Frame 7' entry"));
  CHECK_THAT(ErrorOf<IoError>([&] { LoadFlyingThingsPairs(root / "nothing_here"); }),
             Contains("neither the release layout"));
}

TEST_CASE("flyingthings_hpl_hand_made") {
  const fs::path root = test::ScratchDir("ft_hpl_tiny");
  // Stored in HPL axes (x, z negated): 20 points, pc2 = pc1 + (0.1, 0.2, -0.3) in stored axes.
  std::vector<float> pc1, pc2;
  for (int i = 0; i < 20; ++i) {
    pc1.insert(pc1.end(), {0.1f * i, -0.05f * i, -5.f - i});
    pc2.insert(pc2.end(), {0.1f * i + 0.1f, -0.05f * i + 0.2f, -5.f - i - 0.3f});
  }
  for (const char* id : {"0000000", "0000001"}) {
    fs::create_directories(root / "val" / id);
    WriteNpy(root / "val" / id / "pc1.npy", NpyArray::FromFloat({20, 3}, pc1.data()));
    WriteNpy(root / "val" / id / "pc2.npy", NpyArray::FromFloat({20, 3}, pc2.data()));
  }
  fs::create_directories(root / "train/0000005");
  WriteNpy(root / "train/0000005/pc1.npy", NpyArray::FromFloat({20, 3}, pc1.data()));
  WriteNpy(root / "train/0000005/pc2.npy", NpyArray::FromFloat({20, 3}, pc2.data()));

  const std::vector<SceneFlowPair> all = LoadFlyingThingsHplPairs(root);
  REQUIRE(all.size() == 3);
  CHECK(all[0].name == "train/0000005");
  CHECK(all[1].name == "val/0000000");
  const SceneFlowPair& p = all[1];
  REQUIRE(p.pc1.rows() == 20);
  CHECK(p.pc1(3, 0) == -0.3f);   // x flipped
  CHECK(p.pc1(3, 1) == -0.15f);  // y kept
  CHECK(p.pc1(3, 2) == 8.f);     // z flipped: in front, z > 0
  CHECK(p.flow(3, 0) == Approx(-0.1f));
  CHECK(p.flow(3, 1) == Approx(0.2f));
  CHECK(p.flow(3, 2) == Approx(0.3f));

  FlyingThingsOptions val;
  val.split = "val";
  val.max_pairs = 1;
  REQUIRE(LoadFlyingThingsHplPairs(root, val).size() == 1);
  CHECK(LoadFlyingThingsHplPairs(root / "val").at(1).name == "0000001");
  CHECK(LoadFlyingThingsHplPairs(root / "val/0000001").at(0).name == "0000001");

  // PointPWC sampling: n points each, pc2 with its own seeded indices; deterministic per seed.
  FlyingThingsOptions sampled;
  sampled.split = "val";
  sampled.n_points = 8;
  sampled.seed = 3;
  const auto a = LoadFlyingThingsHplPairs(root, sampled),
             b = LoadFlyingThingsHplPairs(root, sampled);
  REQUIRE(a[0].pc1.rows() == 8);
  REQUIRE(a[0].pc2.rows() == 8);
  CHECK(a[0].pc1 == b[0].pc1);
  CHECK(a[0].pc2 == b[0].pc2);
  CHECK(a[0].pc2 != a[0].pc1 + a[0].flow);  // independent indices: no correspondence
  sampled.seed = 4;
  CHECK(LoadFlyingThingsHplPairs(root, sampled)[0].pc1 != a[0].pc1);
  // More points than the cloud holds: every point once, plus repeats.
  sampled.n_points = 30;
  sampled.resample_pc2 = false;
  const SceneFlowPair big = LoadFlyingThingsHplPairs(root, sampled)[0];
  REQUIRE(big.pc1.rows() == 30);
  CHECK(big.pc1.topRows(20) == p.pc1);
  CHECK((big.pc2 - big.pc1 - big.flow).cwiseAbs().maxCoeff() < 1e-6f);

  FlyingThingsOptions bad;
  bad.split = "validation";
  CHECK_THAT(ErrorOf<InvalidArgument>([&] { LoadFlyingThingsHplPairs(root, bad); }),
             Contains("split"));
}

TEST_CASE("flyingthings_hpl_corrupt_files") {
  const fs::path root = test::ScratchDir("ft_hpl_corrupt");
  const fs::path dir = root / "val" / "0000000";
  fs::create_directories(dir);
  std::vector<float> pts(30, 1.f);
  WriteNpy(dir / "pc1.npy", NpyArray::FromFloat({10, 3}, pts.data()));
  WriteNpy(dir / "pc2.npy", NpyArray::FromFloat({5, 3}, pts.data()));
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsHplPairs(root); }),
             Contains((dir / "pc2.npy").string()) && Contains("index-aligned"));
  WriteNpy(dir / "pc2.npy", NpyArray::FromFloat({15, 2}, pts.data()));
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsHplPairs(root); }), Contains("pc2.npy"));
  WriteNpy(dir / "pc2.npy", NpyArray::FromFloat({10, 3}, pts.data()));
  Truncate(dir / "pc2.npy", 100);
  CHECK_THAT(ErrorOf<FormatError>([&] { LoadFlyingThingsHplPairs(root); }),
             Contains((dir / "pc2.npy").string()));
  fs::remove(dir / "pc2.npy");
  CHECK_THAT(ErrorOf<IoError>([&] { LoadFlyingThingsHplPairs(root); }), Contains("missing"));
  CHECK_THAT(ErrorOf<IoError>([&] { LoadFlyingThingsHplPairs(root / "nope"); }),
             Contains("not a folder"));
}

// The synthetic flyingthings preset, shortened to 3 frames (2 pairs) to keep the test quick.
synth::SynthOptions ShortFlyingThings() {
  synth::SynthOptions options = synth::ParsePreset("flyingthings");
  options.seed = 5;
  options.num_frames = 3;
  return options;
}

TEST_CASE("flyingthings_release_writer_round_trip") {
  const synth::SynthScene scene(ShortFlyingThings());
  const fs::path scratch = test::ScratchDir("ft_writer");
  const fs::path root = scratch / "release";
  synth::WriteFlyingThings(scene, root);
  FlyingThingsOptions options;
  options.max_depth_m = 1e9;  // compare every pixel, not only the near ones
  const std::vector<SceneFlowPair> pairs = LoadFlyingThingsPairs(root, options);
  REQUIRE(pairs.size() == 2);
  CHECK(pairs[0].name == "TRAIN/A/0000/0006");
  CHECK(pairs[1].name == "TRAIN/A/0000/0007");
  CHECK(fs::is_regular_file(root / "frames_cleanpass/TRAIN/A/0000/left/0008.png"));
  CHECK(ReadFlyingThingsCameraData(root / "camera_data/TRAIN/A/0000/camera_data.txt").size() == 3);

  test::CheckFlyingThingsRoundTrip(scene, pairs, options.max_depth_m);

  // The .flo variant loads to the same clouds.
  synth::FlyingThingsWriteOptions flo;
  flo.flow_as_flo = true;
  const fs::path root_flo = scratch / "release_flo";
  synth::WriteFlyingThings(scene, root_flo, flo);
  const std::vector<SceneFlowPair> pairs_flo = LoadFlyingThingsPairs(root_flo, options);
  REQUIRE(pairs_flo.size() == 2);
  CHECK(pairs_flo[1].pc2 == pairs[1].pc2);

  // A scene with another focal length cannot be written in this format.
  synth::SynthOptions other = ShortFlyingThings();
  other.focal_per_width = 1.0;
  CHECK_THAT(
      ErrorOf<InvalidArgument>([&] { synth::WriteFlyingThings(synth::SynthScene(other), root); }),
      Contains("fx = fy = 1050"));
  CHECK(LoadFlyingThingsPairs(root, options).size() == 2);  // the earlier output is intact
}

TEST_CASE("flyingthings_hpl_writer_round_trip") {
  synth::SynthOptions options = ShortFlyingThings();
  options.flow_points = 4000;
  const std::vector<SceneFlowPair> gt = synth::GenerateSceneFlowPairs(options);
  const fs::path root = test::ScratchDir("ft_hpl_writer") / "FlyingThings3D_subset_processed_35m";
  synth::WriteFlyingThingsHpl(gt, root);
  const std::vector<SceneFlowPair> loaded = LoadFlyingThingsHplPairs(root);
  test::CheckFlyingThingsHplRoundTrip(gt, loaded);
  for (size_t k = 0; k < loaded.size(); ++k) CHECK(loaded[k].name == fmt::format("val/{:07d}", k));
}

}  // namespace
}  // namespace lt3d
