#include "reports/model_baselines.h"

#include "baselines/registry.h"

#ifdef LT3D_HAVE_TRACKER
#include "tracker/tracker.h"
#endif

namespace lt3d::reports {
namespace {

const char kChainModel[] = "chain-model";

#ifdef LT3D_HAVE_TRACKER
BaselineResult RunChainModel(const Sequence& seq, const BaselineOptions& options) {
  tracker::TrackOptions track_options;
  track_options.checkpoint =
      options.checkpoint.empty() ? DefaultChainModelCheckpoint() : options.checkpoint;
  track_options.chain = true;
  track_options.progress = options.show_progress;
  tracker::Tracker model(track_options);
  BaselineResult result;
  result.prediction = model.Track(seq);
  result.prediction.method = kChainModel;
  return result;
}
#endif

}  // namespace

std::filesystem::path DefaultChainModelCheckpoint() {
#ifdef LT3D_HAVE_TRACKER
  return tracker::DefaultCheckpoint().parent_path() / "sceneflow.pt";
#else
  return {};
#endif
}

void RegisterModelBaselines() {
  BaselineInfo info;
  info.name = kChainModel;
  info.description =
      "scene-flow chaining of the tracker's stage-1 network (--checkpoint, default "
      "models/cpu/sceneflow.pt)";
  info.lifts_2d = false;
#ifdef LT3D_HAVE_TRACKER
  RegisterBaseline(info, RunChainModel);
#else
  info.unavailable = "chain-model needs a LibTorch build (configure with -DLT3D_WITH_TORCH=ON)";
  RegisterBaseline(info, nullptr);
#endif
}

}  // namespace lt3d::reports
