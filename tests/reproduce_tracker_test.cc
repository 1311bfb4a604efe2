// `lt3d reproduce` with the 3D tracker (builds with LibTorch): its jobs run one per core with the
// bits of a one-thread run, every tracker method lands where the tables look for it, an ablation
// checkpoint is found in the ablations folder, and the numbers of the tracker, chain-model and
// the stage-1 scene flow on this fixed small suite are pinned by reports/golden/reproduce_tracker.json
// (tolerance: reports/golden/reproduce_tracker_tolerance.json). After retraining models/cpu,
// regenerate the golden with `make golden-tracker` (this test with LT3D_UPDATE_GOLDEN=1) and
// commit it with the reason.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hdf5_io.h"
#include "tests/cli_runner.h"
#include "tests/test_util.h"

#ifdef LT3D_HAVE_TRACKER
namespace lt3d {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadFileBytes(path)); }

// `lt3d eval` of a prediction (file or folder) against the GT; the summary mean of one metric.
double EvalMean(const std::string& gt, const fs::path& pred, const std::string& family, const std::string& metric) {
  const fs::path out = pred.string() + "_results.json";
  const auto r = test::RunLt3d("-q eval --gt " + gt + " --pred " + pred.string() + " --metrics " + family +
                               " --bootstrap 0 --out " + out.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return ReadJson(out)["summary"][family][metric]["mean"].get<double>();
}

// The tracker's kubric predictions of `run_dir` with every point moved `fraction` of the way from
// its query to where the tracker put it (0: held still at the query, 0.5: half the motion),
// written under `out`.
void ScaleMotion(const fs::path& run_dir, double fraction, const fs::path& out) {
  fs::create_directories(out);
  for (const auto& entry : fs::directory_iterator(run_dir / "predictions" / "tracker" / "kubric")) {
    std::string video;
    Prediction p = ReadPredictionHdf5(entry.path(), &video);
    TrackSet& tracks = p.tracks;
    for (int i = 0; i < tracks.num_tracks; ++i) {
      const Eigen::Vector3f query(&tracks.query_xyz[3 * i]);
      for (int t = 0; t < tracks.num_frames; ++t) tracks.Xyz(i, t) = query + fraction * (tracks.Xyz(i, t) - query);
    }
    WritePredictionHdf5(out / entry.path().filename(), p, video);
  }
}

// The stage-1 flow of `run_dir` on the flyingthings pairs scaled by `fraction` (0: zero flow).
void ScaleFlow(const fs::path& run_dir, double fraction, const fs::path& out) {
  fs::create_directories(out);
  for (const auto& entry : fs::directory_iterator(run_dir / "predictions" / "tracker-stage1" / "flyingthings")) {
    std::vector<SceneFlowPair> pairs = ReadSceneFlowPairsHdf5(entry.path());
    for (auto& pair : pairs) pair.flow *= static_cast<float>(fraction);
    WriteSceneFlowPairsHdf5(out / entry.path().filename(), pairs);
  }
}

TEST_CASE("lt3d reproduce runs the tracker's jobs side by side with the bits of a one-thread run",
          "[tracker_golden]") {
  const fs::path dir = test::ScratchDir("reproduce_tracker");
  // An "ablation" holding the shipped model itself: found, run, and scored like the tracker
  // without its flow cue.
  const fs::path ablations = dir / "ablations";
  fs::create_directories(ablations / "single-appearance");
  for (const char* file : {"config.json", "track.pt"}) {
    fs::copy_file(fs::path(LT3D_MODELS_DIR) / "cpu" / file, ablations / "single-appearance" / file);
  }
  auto run = [&](int threads, const fs::path& out) {
    const auto r = test::RunLt3d(fmt::format(
        "-q -j {} reproduce --out {} --kubric-videos 2 --odyssey-videos 1 --odyssey-frames 24 --flyingthings-scenes 1 "
        "--trackers-2d oracle2d --interps bilinear --bootstrap 20 --ablations {}",
        threads, out.string(), ablations.string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return nlohmann::json::parse(ReadFileBytes(out / "results.json"));
  };
  const nlohmann::json one = run(1, dir / "one");
  const nlohmann::json two = run(2, dir / "two");
  CHECK(one["methods"] == two["methods"]);

  const nlohmann::json& m = one["methods"];
  for (const char* method : {"tracker", "chain-model", "tracker-single-appearance"}) {
    INFO(method);
    REQUIRE(m.contains(method));
  }

  // The golden: every value of the pinned methods within the tolerance file's bounds.
  const fs::path golden_dir = fs::path(LT3D_SOURCE_DIR) / "reports" / "golden";
  nlohmann::json pinned = {{"schema", one["schema"]},
                           {"note", "tracker, chain-model and tracker-stage1 of tests/reproduce_tracker_test.cc's suite "
                                    "(make golden-tracker)"}};
  for (const char* method : {"tracker", "chain-model", "tracker-stage1"}) pinned["methods"][method] = m[method];
  if (std::getenv("LT3D_UPDATE_GOLDEN") != nullptr) {
    WriteFileAtomic(golden_dir / "reproduce_tracker.json", pinned.dump(1) + "\n");
  }
  WriteFileAtomic(dir / "pinned.json", pinned.dump(1) + "\n");
  const auto compare = test::RunLt3d("compare " + (golden_dir / "reproduce_tracker.json").string() + " " +
                                     (dir / "pinned.json").string() + " --tolerance " +
                                     (golden_dir / "reproduce_tracker_tolerance.json").string());
  INFO(compare.output);
  CHECK(compare.exit_code == 0);

  // The tolerance sits below half the distance to the nearest wrong answers, derived here from
  // the run's own predictions: the tracker holding its queries still or moving them half as far,
  // and the stage-1 network predicting zero or half flow. Measured with the models/cpu of
  // 2026-12-17 (static gate): 3D delta_avg 0.5766, held still 0.5602, half motion 0.5668
  // (tolerance 0.004), so the tracker must beat both by twice the tolerance;
  // EPE3D 0.2324 m, zero flow 0.2381 m, half flow 0.2342 m (tolerance 0.0007 m). So a golden
  // value moved by its tolerance on another machine is still apart from every wrong answer.
  const nlohmann::json tolerance = ReadJson(golden_dir / "reproduce_tracker_tolerance.json");
  const double delta_tolerance = tolerance["default"]["abs"].get<double>();
  double epe_tolerance = -1;
  for (const auto& rule : tolerance["rules"]) {
    if (rule["match"] == "EPE") epe_tolerance = rule["abs"].get<double>();
  }
  REQUIRE(epe_tolerance > 0);
  const std::string kubric_gt = "hdf5:" + (dir / "one" / "data" / "kubric").string();
  const double delta = m["tracker"]["kubric"]["seed3d"]["delta_avg"]["mean"].get<double>();
  ScaleMotion(dir / "one", 0.0, dir / "still");
  ScaleMotion(dir / "one", 0.5, dir / "half");
  const double still = EvalMean(kubric_gt, dir / "still", "seed3d", "delta_avg");
  const double half = EvalMean(kubric_gt, dir / "half", "seed3d", "delta_avg");
  INFO("tracker 3D delta_avg " << delta << ", held still " << still << ", half motion " << half);
  CHECK(delta - still > 2 * delta_tolerance);
  CHECK(delta - half > 2 * delta_tolerance);
  // The 2D-flow cue (tracker/flow_cue.h) is what moves the moving points: the same weights without
  // it are the nearest wrong answer on them (measured 0.2804 against 0.0747 when this check was
  // written; the tracker's value in the golden run is 0.5616 since the eighteenth session's flow).
  const double moving = m["tracker"]["kubric"]["seed3d"]["delta_avg_moving"]["mean"].get<double>();
  const double moving_no_cue = m["tracker-no-flow-cue"]["kubric"]["seed3d"]["delta_avg_moving"]["mean"].get<double>();
  INFO("tracker 3D delta_avg_moving " << moving << ", without the flow cue " << moving_no_cue);
  CHECK(moving - moving_no_cue > 2 * delta_tolerance);

  const fs::path flyingthings = dir / "one" / "data" / "flyingthings";
  const double epe = m["tracker-stage1"]["flyingthings"]["sceneflow"]["EPE3D"]["mean"].get<double>();
  ScaleFlow(dir / "one", 0.0, dir / "zero_flow");
  ScaleFlow(dir / "one", 0.5, dir / "half_flow");
  REQUIRE(fs::directory_iterator(flyingthings) != fs::directory_iterator());
  const fs::path pairs_file = fs::directory_iterator(flyingthings)->path();  // the suite's one scene
  const double zero_epe =
      EvalMean("hdf5:" + pairs_file.string(), dir / "zero_flow" / pairs_file.filename(), "sceneflow", "EPE3D");
  const double half_epe =
      EvalMean("hdf5:" + pairs_file.string(), dir / "half_flow" / pairs_file.filename(), "sceneflow", "EPE3D");
  INFO("stage-1 EPE3D " << epe << " m, zero flow " << zero_epe << " m, half flow " << half_epe << " m");
  CHECK(std::abs(epe - zero_epe) > 2 * epe_tolerance);
  CHECK(std::abs(epe - half_epe) > 2 * epe_tolerance);
  // The paper's ablations run as the network alone (no flow cue): the shipped weights under that
  // name score what tracker-no-flow-cue scores, not what the tracker does.
  CHECK(m["tracker-single-appearance"]["kubric"]["seed3d"] == m["tracker-no-flow-cue"]["kubric"]["seed3d"]);
  CHECK(m["tracker-single-appearance"]["kubric"]["seed3d"] != m["tracker"]["kubric"]["seed3d"]);
  CHECK(m["tracker"].contains("odyssey"));
  // The long videos: the tracker and its stage-1 chaining (the reference of every window), not the ablations.
  CHECK(m["chain-model"].contains("odyssey"));
  CHECK_FALSE(m["tracker-single-appearance"].contains("odyssey"));
  CHECK(m["tracker"]["odyssey"]["odyssey_windows"].contains("delta_avg_full"));
  CHECK(m["chain-model"]["odyssey"]["odyssey_windows"].contains("delta_avg_full"));
  // Selective decoding prunes level 1 (measured 3.7 on the test videos); level 4 is never pruned.
  CHECK(m["tracker"]["kubric"]["tracker_bench"]["compression_ratio_level1"]["mean"].get<double>() > 1.5);
  CHECK(m["tracker"]["kubric"]["tracker_bench"]["compression_ratio_level4"]["mean"].get<double>() == 1.0);
  // The ablations without a checkpoint say where it goes and how to train it.
  const std::string table = ReadFileBytes(dir / "one" / "tables" / "ablations.md");
  CHECK(table.find("no ablation checkpoint at " + (ablations / "no-motion-prior" / "track.pt").string()) !=
        std::string::npos);
  CHECK(table.find("--no-motion-prior") != std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lt3d
#endif
