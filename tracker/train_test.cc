// Tests of training: checkpoints and their sidecars, resume equal to an uninterrupted run, and the
// stage-2 ablation switches reaching the config that inference uses.
#include <unistd.h>

#include <cmath>
#include <filesystem>

// LibTorch first: c10 defines its own CHECK (an abort, not a Catch assertion), and Catch's must win.
#include <torch/torch.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "tracker/internal.h"
#include "tracker/test_nets.h"
#include "tracker/tracker.h"

namespace lt3d::tracker {
namespace {

namespace fs = std::filesystem;

using test::ReadJson;
using test::Scratch;
using test::TinyOptions;
using test::Weights;

}  // namespace

TEST_CASE("train_resume_equals_an_uninterrupted_run", "[tracker]") {
  SetNumThreads(1);  // LibTorch's CPU reductions are bit-stable on one thread
  const fs::path a = Scratch("a"), b = Scratch("b");
  Train(TinyOptions(a, "sceneflow", 3));
  Train(TinyOptions(b, "sceneflow", 2));
  TrainOptions resume = TinyOptions(b, "sceneflow", 3);
  resume.resume = true;
  const TrainSummary summary = Train(resume);
  CHECK(summary.steps == 3);
  CHECK(ReadJson(b / "sceneflow.json").at("step") == 3);
  CHECK(ReadJson(b / "train_log.json").at("sceneflow").size() == 3);  // 2 entries + 1 after resuming
  const auto wa = Weights(a / "sceneflow.pt"), wb = Weights(b / "sceneflow.pt");
  REQUIRE(wa.size() == wb.size());
  REQUIRE(!wa.empty());
  for (size_t i = 0; i < wa.size(); ++i) CHECK(torch::equal(wa[i], wb[i]));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("stage2_ablation_switches_reach_the_inference_config", "[tracker]") {
  SetNumThreads(1);
  const fs::path main = Scratch("main"), ablation = Scratch("single");
  Train(TinyOptions(main, "sceneflow", 1));

  // Into the stage-1 folder itself: refused (it would rewrite the main model's config).
  TrainOptions in_place = TinyOptions(main, "track", 1);
  in_place.ablations.single_appearance = true;
  CHECK_THROWS_AS(Train(in_place), InvalidArgument);
  CHECK(!fs::exists(main / "track.pt"));

  TrainOptions options = TinyOptions(ablation, "track", 1);
  options.init = main / "sceneflow.pt";
  options.ablations.single_appearance = true;
  options.ablations.no_smoothness = true;
  Train(options);
  const TrackerConfig written = TrackerConfig::FromJson(ReadJson(ablation / "config.json"));
  CHECK_FALSE(written.multi_appearance);
  CHECK(written.w_smooth == 0);
  CHECK(written.use_motion_prior);
  CHECK(written.num_points == 200);  // the rest comes from the stage-1 folder, not the preset
  CHECK(ReadJson(ablation / "track.json").at("config").at("multi_appearance") == false);

  TrackOptions track;
  track.checkpoint = ablation / "track.pt";
  const Tracker tracker(track);
  CHECK_FALSE(tracker.Config().multi_appearance);
  CHECK(tracker.Config().w_smooth == 0);
  fs::remove_all(main);
  fs::remove_all(ablation);
}


TEST_CASE("scene_flow_of_the_stage1_network_on_a_pair", "[tracker]") {
  SetNumThreads(1);
  const fs::path dir = Scratch("pair");
  Train(TinyOptions(dir, "sceneflow", 1));
  SceneFlowPair pair;
  pair.name = "translated";
  torch::manual_seed(3);
  const torch::Tensor pc = torch::rand({350, 3}) * 2.0;  // more points than num_points (200): subsampled
  const torch::Tensor colour = torch::rand({350, 3});
  pair.pc1 = Eigen::Map<const PointMatrix>(pc.data_ptr<float>(), 350, 3);
  pair.pc2 = pair.pc1.rowwise() + Eigen::RowVector3f(0.05f, 0.f, 0.f);
  pair.rgb1 = Eigen::Map<const PointMatrix>(colour.data_ptr<float>(), 350, 3);
  pair.rgb2 = pair.rgb1;
  TrackOptions options;
  options.checkpoint = dir / "sceneflow.pt";
  options.chain = true;
  options.threads = 1;
  Tracker tracker(options);
  const PointMatrix flow = tracker.SceneFlow(pair);
  REQUIRE(flow.rows() == 350);
  CHECK(flow.allFinite());
  CHECK(flow != PointMatrix::Zero(350, 3));  // the residual heads are live, not a zero stub
  CHECK(tracker.SceneFlow(pair) == flow);     // deterministic
  SceneFlowPair grey = pair;
  grey.rgb2.resize(0, 3);
  CHECK_THROWS_AS(tracker.SceneFlow(grey), InvalidArgument);
  fs::remove_all(dir);
}

TEST_CASE("SetUpCpuThread flushes denormal floats to zero on the calling thread", "[tracker]") {
  const float tiny = 1e-39f;  // denormal (below FLT_MIN, 1.18e-38)
  SetUpCpuThread(1);
  CHECK((torch::full({16}, tiny) * 2.0f).sum().item<float>() == 0.f);
  CHECK((torch::full({16}, 1e-30f) * 2.0f).sum().item<float>() > 0.f);  // normal values are untouched
}

TEST_CASE("train_scene_pool_is_checked_and_recorded", "[tracker]") {
  SetNumThreads(1);
  const fs::path dir = Scratch("pool");
  TrainOptions bad = TinyOptions(dir, "sceneflow", 1);
  bad.scene_pool = -1;
  CHECK_THROWS_AS(Train(bad), InvalidArgument);
  TrainOptions pool = TinyOptions(dir, "sceneflow", 2);
  pool.scene_pool = 1;
  Train(pool);
  CHECK(ReadJson(dir / "sceneflow.json").at("scene_pool") == 1);
  // 2 samples per scene: the first two steps are scene 0 either way, so a pooled and an ordinary
  // run agree; after them the ordinary run moves on to scene 1 while the pool stays on scene 0.
  const fs::path plain = Scratch("pool_plain");
  Train(TinyOptions(plain, "sceneflow", 2));
  auto same = [](const fs::path& a, const fs::path& b) {
    const auto wa = Weights(a), wb = Weights(b);
    REQUIRE(wa.size() == wb.size());
    for (size_t i = 0; i < wa.size(); ++i) {
      if (!torch::equal(wa[i], wb[i])) return false;
    }
    return true;
  };
  CHECK(same(dir / "sceneflow.pt", plain / "sceneflow.pt"));
  const fs::path pooled4 = Scratch("pool4"), plain4 = Scratch("plain4");
  TrainOptions pool4 = TinyOptions(pooled4, "sceneflow", 4);
  pool4.scene_pool = 1;
  Train(pool4);
  Train(TinyOptions(plain4, "sceneflow", 4));
  CHECK_FALSE(same(pooled4 / "sceneflow.pt", plain4 / "sceneflow.pt"));
  fs::remove_all(pooled4);
  fs::remove_all(plain4);
  fs::remove_all(dir);
  fs::remove_all(plain);
}

}  // namespace lt3d::tracker

namespace lt3d::tracker {
namespace {

TEST_CASE("translation_probe_learns_a_rigid_translation_in_40_steps", "[tracker]") {
  SetNumThreads(1);
  TranslationProbeOptions options;
  options.steps = 40;
  options.scenes = 1;
  options.log_every = 20;
  const TranslationProbeResult r = RunTranslationProbe(options);
  REQUIRE(r.step == std::vector<int>{20, 40});
  REQUIRE(r.error_m.size() == 2);
  // Measured (global translation, 1 scene, seed 0): steps 1-20 error 0.335 m against 0.267 m of
  // predicting no motion (ratio 1.26: the initial network predicts motion of its own), steps
  // 21-40 error 0.237 m against 0.275 m (ratio 0.86; 0.78 over steps 41-60). A network that
  // does not learn the translation stays at ratio 1 or above (the cpu model before its fix:
  // 1.001 after 400 steps, models/cpu/README.md), so the bound 0.93 sits between the two; and
  // the error must fall by a sixth from the first window (measured: by 29%).
  const double ratio = r.error_m[1] / r.static_error_m[1];
  INFO("error " << r.error_m[0] << ", " << r.error_m[1] << " m; no motion " << r.static_error_m[0] << ", "
                << r.static_error_m[1] << " m");
  CHECK(ratio < 0.93);
  CHECK(r.error_m[1] < 0.83 * r.error_m[0]);
  // Half the queries sit on the cloud that moved by 0.06-0.3 m: the no-motion error is of that size.
  for (double e : r.static_error_m) {
    CHECK(e > 0.03);
    CHECK(e < 0.3 * std::sqrt(3.0));
  }
  options.radius_m = 0;
  CHECK_THROWS_AS(RunTranslationProbe(options), InvalidArgument);
}

}  // namespace
}  // namespace lt3d::tracker
