#include "baselines/registry.h"

#include <memory>
#include <mutex>

#include <fmt/format.h>

#include "core/error.h"

namespace lt3d {

namespace {

// Why a LibTorch-only baseline does not run in this build; empty in builds with LibTorch.
std::string NeedsTorch(const std::string& name) {
  if (HasNeuralSceneFlow()) return "";
  return fmt::format("{} needs a LibTorch build (configure with -DLT3D_WITH_TORCH=ON)", name);
}

const std::vector<BaselineInfo>& BuiltinBaselines() {
  static const std::vector<BaselineInfo> kBaselines = {
      {"klt",
       "pyramidal Lucas-Kanade tracks (OpenCV, 21x21, 3 levels) lifted with depth",
       true,
       false,
       ""},
      {"dis", "DIS optical flow chained frame to frame, lifted with depth", true, false, ""},
      {"oracle2d",
       "GT 2D tracks with Gaussian jitter and slips (a very good 2D tracker), lifted",
       true,
       false,
       ""},
      {"external",
       "another tracker's 2D output (--pred2d: TAPIR/CoTracker .npz or lt3d .h5), lifted",
       true,
       true,
       ""},
      {"chain-gt",
       "scene-flow chaining of GT-derived flow (+ noise), kNN-interpolated",
       false,
       false,
       ""},
      {"chain-nsfp",
       "scene-flow chaining of Neural Scene Flow Prior (per-pair MLP fit, LibTorch CPU)",
       false,
       false,
       NeedsTorch("chain-nsfp")},
      {"chain-fastnsf",
       "scene-flow chaining of Fast Neural Scene Flow (distance-transform loss, LibTorch CPU)",
       false,
       false,
       NeedsTorch("chain-fastnsf")},
      {"static",
       "every query held at its query point (world frame) in every frame, predicted visible",
       false,
       false,
       ""},
  };
  return kBaselines;
}

struct RegisteredBaseline {
  BaselineInfo info;
  BaselineRunner runner;
};

// The baselines registered by the layers above (RegisterBaseline), guarded by RegistryMutex().
std::vector<RegisteredBaseline>& Registered() {
  static std::vector<RegisteredBaseline> registered;
  return registered;
}

std::mutex& RegistryMutex() {
  static std::mutex mutex;
  return mutex;
}

bool IsBuiltin(const std::string& name) {
  for (const BaselineInfo& info : BuiltinBaselines()) {
    if (info.name == name) return true;
  }
  return false;
}

// The runner of registered baseline `name`; empty when it is built-in or cannot run here.
BaselineRunner FindRunner(const std::string& name) {
  const std::lock_guard<std::mutex> lock(RegistryMutex());
  for (const RegisteredBaseline& entry : Registered()) {
    if (entry.info.name == name) return entry.runner;
  }
  return nullptr;
}

}  // namespace

std::vector<BaselineInfo> Baselines() {
  std::vector<BaselineInfo> all = BuiltinBaselines();
  const std::lock_guard<std::mutex> lock(RegistryMutex());
  for (const RegisteredBaseline& entry : Registered()) all.push_back(entry.info);
  return all;
}

BaselineInfo FindBaseline(const std::string& name) {
  std::string known;
  for (const BaselineInfo& info : Baselines()) {
    if (info.name == name) return info;
    known += (known.empty() ? "" : ", ") + info.name;
  }
  throw InvalidArgument(fmt::format("unknown baseline '{}' (known: {})", name, known));
}

void RegisterBaseline(BaselineInfo info, BaselineRunner runner) {
  LT3D_CHECK_INPUT(!IsBuiltin(info.name),
                   InvalidArgument,
                   "baseline {} is built in and cannot be registered",
                   info.name);
  LT3D_CHECK_INPUT(static_cast<bool>(runner) == info.unavailable.empty(),
                   InvalidArgument,
                   "baseline {}: give either a runner or the reason it cannot run, not {}",
                   info.name,
                   runner ? "both" : "neither");
  const std::lock_guard<std::mutex> lock(RegistryMutex());
  for (RegisteredBaseline& entry : Registered()) {
    if (entry.info.name == info.name) {
      entry = {std::move(info), std::move(runner)};
      return;
    }
  }
  Registered().push_back({std::move(info), std::move(runner)});
}

std::string BaselineOptions::Validate() const {
  for (const std::string& why : {lift.Validate(),
                                 klt.Validate(),
                                 dis.Validate(),
                                 oracle2d.Validate(),
                                 oracle_flow.Validate(),
                                 nsfp.Validate(),
                                 fastnsf.Validate(),
                                 chain.Validate()}) {
    if (!why.empty()) return why;
  }
  if (!pred2d.empty()) return PredictionSpecError(pred2d.string());
  return "";
}

std::string BaselineResult::Summary() const {
  const TrackSet& tracks = prediction.tracks;
  long occluded = 0;
  for (const uint8_t o : tracks.occluded) occluded += o;
  const double share = tracks.occluded.empty() ? 0.0 : 100.0 * occluded / tracks.occluded.size();
  std::string text = fmt::format("{}: {} tracks x {} frames, {:.1f}% predicted occluded",
                                 prediction.method,
                                 tracks.num_tracks,
                                 tracks.num_frames,
                                 share);
  if (lifted) text += "\n" + lift_stats.Summary();
  return text;
}

BaselineResult RunBaseline(const std::string& name,
                           const Sequence& seq,
                           const BaselineOptions& options) {
  const BaselineInfo info = FindBaseline(name);
  LT3D_CHECK_INPUT(info.unavailable.empty(), InvalidArgument, "{}", info.unavailable);
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "baseline {}: {}", name, why);
  LT3D_CHECK_INPUT(seq.gt.has_value(),
                   InvalidArgument,
                   "baseline {}: sequence {} has no GT tracks, whose queries the baselines track",
                   name,
                   seq.name);
  const std::string seq_why = seq.Validate();
  LT3D_CHECK_INPUT(
      seq_why.empty(), InvalidArgument, "baseline {}: sequence {}: {}", name, seq.name, seq_why);
  if (const BaselineRunner runner = FindRunner(name)) return runner(seq, options);

  const TrackSet& queries = *seq.gt;
  const std::string label = options.show_progress ? fmt::format("{} {}", name, seq.name) : "";
  BaselineResult result;
  if (name == "static") {
    result.prediction.tracks = HoldQueriesStill(queries, seq.cameras);
    result.prediction.method = name;
    return result;
  }
  if (!info.lifts_2d) {
    ChainOptions chain = options.chain;
    chain.progress_label = label;
    std::unique_ptr<SceneFlowEstimator> estimator;
    if (name == "chain-gt") {
      estimator = std::make_unique<OracleSceneFlow>(queries, options.oracle_flow);
    } else {
      estimator = name == "chain-nsfp" ? MakeNeuralSceneFlow("nsfp", options.nsfp)
                                       : MakeNeuralSceneFlow("fastnsf", options.fastnsf);
    }
    result.prediction.tracks = ChainSceneFlow(seq, queries, *estimator, chain);
    result.prediction.method = name;
    return result;
  }

  std::unique_ptr<Tracker2D> tracker;
  std::string method = name;
  if (name == "klt") {
    KltOptions klt = options.klt;
    klt.progress_label = label;
    tracker = std::make_unique<KltTracker>(klt);
  } else if (name == "dis") {
    DisOptions dis = options.dis;
    dis.progress_label = label;
    tracker = std::make_unique<DisFlowTracker>(dis);
    method = "dis-" + DisPresetName(ResolveDisPreset(dis.preset, seq.width, seq.height));
    const double upscale = ResolveDisUpscale(dis.small_frame_upscale, seq.width, seq.height);
    if (upscale != 1) method += fmt::format("-x{:g}", upscale);
    if (dis.variational_iterations >= 0) method += fmt::format("-v{}", dis.variational_iterations);
    if (dis.gradient_iterations >= 0) method += fmt::format("-g{}", dis.gradient_iterations);
  } else if (name == "oracle2d") {
    tracker = std::make_unique<Oracle2DTracker>(queries, options.oracle2d);
  } else {
    LT3D_CHECK_INPUT(!options.pred2d.empty(),
                     InvalidArgument,
                     "baseline external needs a 2D prediction file (pred2d)");
    tracker = std::make_unique<External2DTracker>(options.pred2d, options.coords);
  }
  result.tracks_2d = tracker->Track(seq, queries);
  LiftResult lifted = LiftTracks(seq, result.tracks_2d, options.lift);
  result.prediction.tracks = std::move(lifted.tracks);
  result.prediction.method = method + "+" + InterpName(options.lift.sampling.interp);
  result.lifted = true;
  result.lift_stats = lifted.stats;
  return result;
}

}  // namespace lt3d
