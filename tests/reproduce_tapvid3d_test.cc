// `lt3d reproduce --suite tapvid3d --root DIR [--depth DIR]`: TAPVid-3D videos (here ones the
// TAPVid-3D writer made, in the manifest's <split>/<source>/ layout) fill the TAPVid-3D table per
// source and overall; methods that need depth run only with --depth.
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hdf5_io.h"
#include "core/npy.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;

const char kSmall[] = " --trackers-2d oracle2d --interps bilinear --methods-3d static,chain-gt --no-tracker --bootstrap 20";

// One synthetic Kubric-like video as a TAPVid-3D file under root/tapvid3d/minival/<source>/<stem>.npz
// and its depth maps (T,H,W) as depth/<source>/<stem>.npy.
void AddVideo(const fs::path& dir, int seed, const std::string& source, const std::string& stem) {
  const std::string common = "-q synth --preset kubric --seed " + std::to_string(seed) + " --frames 12 --tracks 64";
  const fs::path npz_dir = dir / ("npz" + std::to_string(seed));
  const auto npz = test::RunLt3d(common + " --format tapvid3d --out " + npz_dir.string());
  REQUIRE(npz.exit_code == 0);
  const fs::path target = dir / "root" / "tapvid3d" / "minival" / source / (stem + ".npz");
  fs::create_directories(target.parent_path());
  fs::copy_file(fs::directory_iterator(npz_dir)->path(), target);
  const fs::path h5_dir = dir / ("h5" + std::to_string(seed));
  const auto h5 = test::RunLt3d(common + " --format hdf5 --out " + h5_dir.string());
  REQUIRE(h5.exit_code == 0);
  const Sequence seq = ReadSequenceHdf5(fs::directory_iterator(h5_dir)->path());
  std::vector<float> depth;
  for (int t = 0; t < seq.NumFrames(); ++t) {
    const cv::Mat d = seq.frames->Load(t).depth;
    depth.insert(depth.end(), d.ptr<float>(), d.ptr<float>() + d.total());
  }
  fs::create_directories(dir / "depth" / source);
  WriteNpy(dir / "depth" / source / (stem + ".npy"),
           NpyArray::FromFloat({size_t(seq.NumFrames()), size_t(seq.height), size_t(seq.width)}, depth.data()));
}

TEST_CASE("lt3d reproduce --suite tapvid3d fills the TAPVid-3D table per source, depth-needing methods with --depth only") {
  const fs::path dir = test::ScratchDir("reproduce_tapvid3d");
  AddVideo(dir, 2000000, "drivetrack", "tapvid3d_a");
  AddVideo(dir, 2000001, "pstudio", "b");
  const std::string suite = "-q reproduce --suite tapvid3d --root " + (dir / "root").string();

  const auto plain = test::RunLt3d(suite + " --out " + (dir / "plain").string() + kSmall);
  INFO(plain.output);
  REQUIRE(plain.exit_code == 0);
  const auto results = nlohmann::json::parse(ReadFileBytes(dir / "plain" / "results.json"));
  const auto& held = results["methods"]["static"]["tapvid3d"];
  CHECK(held["tapvid3d"]["average_pts_within_thresh"]["num_videos"] == 2);
  CHECK(held.contains("tapvid3d_drivetrack"));
  CHECK(held.contains("tapvid3d_pstudio"));
  // The benchmark number is the mean of the two source means.
  const double overall = held["tapvid3d_overall"]["average_pts_within_thresh"]["mean"].get<double>();
  const double drivetrack = held["tapvid3d_drivetrack"]["average_pts_within_thresh"]["mean"].get<double>();
  const double pstudio = held["tapvid3d_pstudio"]["average_pts_within_thresh"]["mean"].get<double>();
  CHECK(overall == Approx((drivetrack + pstudio) / 2).margin(1e-12));
  const bool oracle_ran = results["methods"].contains("oracle2d+bilinear");
  CHECK_FALSE(oracle_ran);
  const std::string table = ReadFileBytes(dir / "plain" / "tables" / "tapvid3d.md");
  CHECK(table.find("real TAPVid-3D minival (2 videos") != std::string::npos);
  CHECK(table.find("needs depth, which TAPVid-3D does not ship (lt3d reproduce --depth DIR") != std::string::npos);

  // Another scaling is an option: the table names it, and the numbers are that scaling's.
  const auto unscaled = test::RunLt3d(suite + " --tapvid3d-scaling none --out " + (dir / "none").string() + kSmall);
  INFO(unscaled.output);
  REQUIRE(unscaled.exit_code == 0);
  CHECK(ReadFileBytes(dir / "none" / "tables" / "tapvid3d.md").find("none scaling") != std::string::npos);
  const auto none = nlohmann::json::parse(ReadFileBytes(dir / "none" / "results.json"));
  CHECK(none["methods"]["static"]["tapvid3d"]["tapvid3d_overall"]["average_pts_within_thresh"]["mean"].get<double>() !=
        overall);
  const auto neighbourhood = test::RunLt3d(suite + " --tapvid3d-scaling local_neighborhood --out " +
                                           (dir / "ln").string() + kSmall);
  CHECK(neighbourhood.exit_code == 1);
  CHECK(neighbourhood.output.find("local_neighborhood is trackwise only") != std::string::npos);

  // With depth: the oracle's 2D tracks lifted with the true depth land far closer than static.
  const auto with = test::RunLt3d(suite + " --depth " + (dir / "depth").string() + " --out " + (dir / "depth_out").string() +
                                  kSmall);
  INFO(with.output);
  REQUIRE(with.exit_code == 0);
  const auto lifted = nlohmann::json::parse(ReadFileBytes(dir / "depth_out" / "results.json"));
  const double oracle =
      lifted["methods"]["oracle2d+bilinear"]["tapvid3d"]["tapvid3d_overall"]["average_pts_within_thresh"]["mean"];
  const double held_still =
      lifted["methods"]["static"]["tapvid3d"]["tapvid3d_overall"]["average_pts_within_thresh"]["mean"];
  CHECK(held_still == Approx(overall).margin(1e-12));  // static does not read depth
  CHECK(oracle > held_still + 0.1);

  // A depth file of the wrong shape is refused naming it.
  WriteNpy(dir / "depth" / "pstudio" / "b.npy", NpyArray::FromFloat({2, 3}, std::vector<float>(6, 1.f).data()));
  const auto bad = test::RunLt3d(suite + " --depth " + (dir / "depth").string() + " --out " + (dir / "bad").string() + kSmall);
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("b.npy: depth of shape (2, 3) (expected (T,H,W) = (12, ") != std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
