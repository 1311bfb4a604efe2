// `lt3d reproduce --external-3d NAME=DIR[:camera|world]`: externally computed 3D predictions
// (TAPVid-3D npz layout or lt3d .h5) are scored without lifting in every 3D table, a frame
// mix-up cannot pass unseen, and folders that do not match the suite fail before any work with
// one line naming the first bad file and what was expected.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hdf5_io.h"
#include "core/npz.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;

std::string Args(const fs::path& out) {
  return "-q reproduce --out " + out.string() +
         " --kubric-videos 2 --odyssey-videos 0 --flyingthings-scenes 0 --trackers-2d oracle2d --interps bilinear"
         " --methods-3d static --no-tracker --bootstrap 20";
}

// Writes the GT of every kubric video under `data` as a TAPVid-3D npz into `dir`: positions in each
// frame's camera frame (in_camera) or in the world frame, visibility = not occluded, less the
// last `drop_tracks` tracks. Tracks in `nan_tracks` of the first video written are NaN in every
// frame; returns how many of their points are valid and visible in the GT.
long WriteGtAsNpz(const fs::path& data, const fs::path& dir, bool in_camera, int drop_tracks = 0,
                  const std::vector<int>& nan_tracks = {}) {
  fs::create_directories(dir);
  bool first = true;
  long nan_visible = 0;
  for (const auto& entry : fs::directory_iterator(data)) {
    const Sequence seq = ReadSequenceHdf5(entry.path());
    const TrackSet& gt = *seq.gt;
    const int n = gt.num_tracks - drop_tracks, T = gt.num_frames;
    std::vector<float> xyz;
    std::vector<uint8_t> visible;
    for (int t = 0; t < T; ++t) {
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d x = gt.Xyz(i, t).cast<double>();
        if (in_camera) x = seq.cameras[t].cam_from_world * x;
        const bool nan = first && std::find(nan_tracks.begin(), nan_tracks.end(), i) != nan_tracks.end();
        for (int k = 0; k < 3; ++k) xyz.push_back(nan ? std::nanf("") : static_cast<float>(x[k]));
        nan_visible += nan && gt.Valid(i, t) && !gt.Occluded(i, t);
        visible.push_back(!gt.Occluded(i, t));
      }
    }
    WriteNpz(dir / (seq.name + ".npz"),
             {{"tracks_XYZ", NpyArray::FromFloat({size_t(T), size_t(n), 3}, xyz.data())},
              {"visibility", NpyArray::FromBool({size_t(T), size_t(n)}, visible.data())}},
             false);
    first = false;
  }
  return nan_visible;
}

TEST_CASE("lt3d reproduce scores external 3D predictions directly, and a frame mix-up scores far lower") {
  const fs::path dir = test::ScratchDir("reproduce_external_3d");
  const fs::path out = dir / "out";
  const auto plain = test::RunLt3d(Args(out));
  INFO(plain.output);
  REQUIRE(plain.exit_code == 0);
  const fs::path data = out / "data" / "kubric";
  WriteGtAsNpz(data, dir / "cam", true);
  WriteGtAsNpz(data, dir / "world", false);
  const long nan_visible = WriteGtAsNpz(data, dir / "nan", true, 0, {0, 1});
  REQUIRE(nan_visible > 0);

  // The same output folder: the data and the built-in methods come from the cache.
  const auto with = test::RunLt3d(Args(out) + " --external-3d gt=" + (dir / "cam").string() +
                                  " --external-3d gt-world=" + (dir / "world").string() + ":world" +
                                  " --external-3d cam-as-world=" + (dir / "cam").string() + ":world" +
                                  " --external-3d world-as-cam=" + (dir / "world").string() +
                                  " --external-3d spatialtracker=" + (dir / "nan").string());
  INFO(with.output);
  REQUIRE(with.exit_code == 0);
  const auto results = nlohmann::json::parse(ReadFileBytes(out / "results.json"));
  const auto seed3d = [&](const std::string& method, const std::string& metric) {
    return results["methods"][method]["kubric"]["seed3d"][metric]["mean"].get<double>();
  };
  // The GT itself, in the camera frame as TAPVid-3D writes it, or in the world frame said so.
  for (const char* method : {"gt", "gt-world"}) {
    INFO(method);
    CHECK(seed3d(method, "delta_avg") == 1.0);
    CHECK(seed3d(method, "delta_avg_occluded") == 1.0);
    CHECK(seed3d(method, "survival_rate") == 1.0);
    CHECK(seed3d(method, "occlusion_accuracy") == 1.0);
  }
  // The frames swapped: the camera stands metres from the scene, so nothing is within 16 cm;
  // holding every query still (static) scores far above either.
  const double held_still = seed3d("static", "delta_avg");
  for (const char* method : {"cam-as-world", "world-as-cam"}) {
    INFO(method);
    CHECK(seed3d(method, "delta_avg") < 0.1);
    CHECK(seed3d(method, "delta_avg") < held_still / 2);
  }
  // NaN where the GT is visible is allowed, counted, and scored as a miss.
  CHECK(seed3d("spatialtracker", "delta_avg") < 1.0);
  CHECK(seed3d("spatialtracker", "delta_avg") > 0.9);
  const std::string stages = ReadFileBytes(out / "reproduce.json");
  CHECK(stages.find(fmt::format("spatialtracker: 2 files from {} (camera frame for .npz), scored without lifting; {} "
                                "points NaN where the GT is visible",
                                (dir / "nan").string(), nan_visible)) != std::string::npos);
  CHECK(stages.find("gt: 2 files from " + (dir / "cam").string() + " (camera frame for .npz), scored without lifting; 0 "
                    "points NaN") != std::string::npos);
  const auto kubric = ReadFileBytes(out / "tables" / "kubric3d.md");
  const auto row = [&](const std::string& label) {
    const auto at = kubric.find("| " + label + " |");
    REQUIRE(at != std::string::npos);
    return kubric.substr(at, kubric.find('\n', at) - at);
  };
  CHECK(row("SpatialTracker (external 3D)").find("not given") == std::string::npos);
  CHECK(row("gt (external 3D)").find("100.0 [100.0, 100.0]") != std::string::npos);
  CHECK(row("DELTA (external 3D)").find("external 3D predictions not given (lt3d reproduce --external-3d delta=DIR") !=
        std::string::npos);
  CHECK(row("queries held still").find("100.0 [100.0, 100.0]") != std::string::npos);  // δavg static
  // The TAPVid-3D table, filled from the synthetic Kubric videos and saying so: the GT scores
  // 3D AJ, APD3D and OA 100; read in the wrong frame, the median scaling cannot rescue it.
  const std::string tapvid3d = ReadFileBytes(out / "tables" / "tapvid3d.md");
  CHECK(tapvid3d.find("not the TAPVid-3D benchmark videos") != std::string::npos);
  const auto tapvid3d_row = [&](const std::string& label) {
    const auto at = tapvid3d.find("| " + label + " |");
    REQUIRE(at != std::string::npos);
    return tapvid3d.substr(at, tapvid3d.find('\n', at) - at);
  };
  CHECK(tapvid3d_row("gt (external 3D)").find("| 100.0 [100.0, 100.0] | 100.0 [100.0, 100.0] | 100.0 [100.0, 100.0] |") !=
        std::string::npos);
  const double swapped_apd =
      results["methods"]["cam-as-world"]["kubric"]["tapvid3d"]["average_pts_within_thresh"]["mean"].get<double>();
  CHECK(swapped_apd < 0.5);
  // Every 3D table of the run has the external rows.
  for (const char* table : {"novelview", "kubric2d", "tapvid3d"}) {
    INFO(table);
    CHECK(ReadFileBytes(out / "tables" / (std::string(table) + ".md")).find("| gt (external 3D) |") !=
          std::string::npos);
  }

  // Folders that do not match the suite fail before any work, naming the first bad file.
  WriteGtAsNpz(data, dir / "short", true, 1);
  fs::create_directories(dir / "partial");
  fs::copy_file(fs::directory_iterator(dir / "cam")->path(), dir / "partial" / fs::directory_iterator(dir / "cam")->path().filename());
  fs::create_directories(dir / "flat");
  for (const auto& entry : fs::directory_iterator(data)) {
    const TrackSet gt = ReadTrackSetHdf5(entry.path());
    WriteNpz(dir / "flat" / (entry.path().stem().string() + ".npz"),
             {{"tracks", NpyArray::FromFloat({size_t(gt.num_tracks), size_t(gt.num_frames), 2}, gt.uv.data())},
              {"occluded", NpyArray::FromBool({size_t(gt.num_tracks), size_t(gt.num_frames)}, gt.occluded.data())}},
             false);
  }
  struct Case {
    std::string external;
    std::string message;
  };
  for (const Case& c :
       {Case{"bad", "expected NAME=DIR, NAME=DIR:camera or NAME=DIR:world"},
        Case{"bad=" + (dir / "cam").string() + ":pixel", "is not a folder"},
        Case{"static=" + (dir / "cam").string(), "external-3d name 'static' is the name of a built-in method"},
        Case{"bad=" + (dir / "partial").string(), "has files for 1 of the 2 kubric videos"},
        Case{"bad=" + (dir / "short").string(), "key 'tracks_XYZ': shape (24, 255, 3) (expected (24, 256, 3)"},
        Case{"bad=" + (dir / "flat").string(), "a tapvid2d-npz file holds 2D tracks only (expected tracks_XYZ (T,N,3)"}}) {
    INFO(c.external);
    const auto r = test::RunLt3d(Args(out) + " --external-3d " + c.external);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("lt3d: error:") != std::string::npos);
    CHECK(r.output.find(c.message) != std::string::npos);
    CHECK_FALSE(fs::exists(out / "predictions" / "bad"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
