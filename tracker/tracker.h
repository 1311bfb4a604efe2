// The 3D tracker's public entry points (no LibTorch types, so any module may include this):
// point clouds from frames, training (`lt3d train`) and online inference (`lt3d track`).
//
// Checkpoint folder layout (what `lt3d train --out DIR` writes; models/cpu is one):
//   DIR/config.json                    the TrackerConfig
//   DIR/<stage>.pt                     model weights (torch::save), stage = sceneflow | track
//   DIR/<stage>_optimizer.pt           Adam state, for --resume (not shipped)
//   DIR/<stage>.json                   sidecar: stage, config, data seed, step, losses, validation
//                                      (and world_size when trained on several ranks)
//   DIR/train_log.json                 per stage, the logged steps (loss terms, throughput)
// The `track` stage starts from DIR/sceneflow.pt. Inference takes a <stage>.pt path and reads
// DIR/config.json next to it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/sequence.h"
#include "core/tracks.h"
#include "tracker/config.h"
#include "tracker/distributed.h"
#include "tracker/flow_cue.h"

namespace lt3d::tracker {

using PointMatrix = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A frame's points in the world frame with their colours in [0, 1]: the pixels with depth,
// back-projected with K and cam_from_world; at most num_points of them, a random subset drawn
// with `seed` (deterministic).
struct FrameCloud {
  PointMatrix xyz;
  PointMatrix rgb;
};
FrameCloud MakeFrameCloud(const FrameData& frame, const Camera& camera, int num_points, uint64_t seed);

// The paper's ablations and the selective-decoding switch, applied on top of a config. The
// first three change only stage 2 (fusion and its losses), so a stage-2 ablation starts from an
// ordinary stage-1 checkpoint.
struct Ablations {
  bool single_appearance = false;
  bool no_motion_prior = false;
  bool no_smoothness = false;
  bool full_decoding = false;
  bool no_static_gate = false;  // beyond the paper: the stage-2 static gate off (TrackerConfig::static_gate)
  bool Any() const { return single_appearance || no_motion_prior || no_smoothness || full_decoding || no_static_gate; }
  void ApplyTo(TrackerConfig& config) const;
};

struct TrainOptions {
  std::string stage = "sceneflow";  // "sceneflow" (stage 1) or "track" (stage 2)
  TrackerConfig config;             // stage 1 (stage 2 and --resume read the folder's config.json)
  Ablations ablations;              // applied to whichever config the stage starts from
  std::filesystem::path out_dir;
  // Stage 2: the stage-1 weights to start from (default out_dir/sceneflow.pt). From another folder
  // (an ablation beside the main model), that folder's config.json plus `ablations` becomes
  // out_dir/config.json, so inference from out_dir/track.pt uses the ablated model.
  std::filesystem::path init;
  bool resume = false;
  std::string device = "cpu";  // "cpu" | "cuda"
  int steps = -1;         // -1: the config's sceneflow_steps / track_steps
  uint64_t seed = 0;      // model initialisation and data sampling
  int val_scenes = 2;     // validation scenes (val seed range) at the end of training
  // > 0: draw the training samples from the first scene_pool scenes only (a diagnostic: can the
  // network fit a few scenes, as opposed to generalising to new ones?).
  int scene_pool = 0;
  int log_every = 10;
  int checkpoint_every = 100;
  // Data-parallel training (tracker/distributed.h; ReadDistributedEnv() fills it from the
  // environment). With world size W > 1 the config's batch stays the global batch: rank r computes
  // samples r, r+W, ... of every step's batch, so the samples, the loss normalisation (by the global
  // batch) and hence the training are those of one process up to float rounding; gradients are
  // summed over the ranks. Every rank reads the folder (a shared filesystem: config, --init,
  // --resume state), rank 0's weights are broadcast before the first step, and rank 0 alone writes
  // config.json, checkpoints, sidecars, the log and validation. CPU only (ProcessGroupGloo).
  DistributedEnv distributed;
  int dist_timeout_s = 300;  // the longest wait of any collective (and of the rendezvous)

  void Validate() const;  // throws InvalidArgument
};

struct TrainSummary {
  int steps = 0;
  double last_loss = 0;
  double val_error_m = 0;  // stage 1: mean flow end-point error; stage 2: mean track error
  double seconds = 0;
  std::filesystem::path checkpoint;
  int rank = 0, world_size = 1;  // of this process in data-parallel training
};

// Trains one stage, writing the checkpoint folder (see the top comment). Scenes come from the
// synthetic kubric-like generator, seeds synth::kTrainSeedBase + i; validation uses
// kValSeedBase + i. Test seeds are never used.
TrainSummary Train(const TrainOptions& options);

// A diagnostic of the stage-1 network alone: can it learn a known displacement? Frames are
// clouds (num_points, world frame) of the first `scenes` training scenes (every 8th frame); each
// step moves one of them by a random vector of length radius_m * U(0.2, 1), either whole
// (`object` false: a rigid translation of an identical cloud) or only its points within 1 m of a
// random point (a patch that tears away), and fits the motion of 256 queries (half on moved points)
// with the stage-1 L1 loss over levels (Adam, config lr). The numbers behind the fix of the cpu
// model that learned no motion (models/cpu/README.md).
struct TranslationProbeOptions {
  bool object = false;
  int steps = 400;
  int scenes = 4;
  double radius_m = 0.3;
  uint64_t seed = 0;
  int log_every = 20;
};

struct TranslationProbeResult {
  // Per window of log_every steps: the last step, the mean L1 error of the level-0 motion and the
  // mean L1 norm of the true motion (the error of predicting none).
  std::vector<int> step;
  std::vector<double> error_m, static_error_m;
  double seconds = 0;
};
TranslationProbeResult RunTranslationProbe(const TranslationProbeOptions& options);

struct TrackOptions {
  std::filesystem::path checkpoint;  // a <stage>.pt; empty: DefaultCheckpoint()
  // Chain the network frame to frame without memory or motion prior (the stage-1 "scene flow
  // chaining" baseline); occlusion is not predicted then.
  bool chain = false;
  std::string device = "cpu";  // "cpu" | "cuda" (the build's LibTorch must have CUDA)
  int num_points = 0;  // 0: the config's
  // Passes of the query pipeline per frame (TrackerConfig::refine_iterations; 0: the config's).
  int refine_iterations = 0;
  // Apply the checkpoint's static gate (TrackerConfig::static_gate) in fusion mode; false runs the
  // same weights with every query's motion applied (the gate's ablation without retraining).
  bool static_gate = true;
  // Move the queries the static gate judges moving by the 2D-flow cue (tracker/flow_cue.h) where it
  // proposes a position, by the network's motion elsewhere; false: the network's motion everywhere.
  // Needs the gate (fusion mode with static_gate on).
  bool flow_cue = true;
  FlowCueOptions flow_cue_options;
  // LibTorch intra-op threads of this tracker's calls, set in the calling thread (0: NumThreads()).
  // 1 lets several trackers run side by side in a parallel loop, each with the bits of a 1-thread run.
  int threads = 0;
  bool progress = false;
};

// The shipped model: <source>/models/cpu/track.pt.
std::filesystem::path DefaultCheckpoint();

struct TrackStats {
  int frames = 0;          // frames processed (forward + backward passes)
  double seconds = 0;
  std::vector<double> compression_ratio;  // per level, mean over frames
  // Frames this call encoded with the backbone, and frames it took encoded from a FrameCache
  // (its own, for the second direction, or the caller's).
  int frames_encoded = 0, frames_reused = 0;
  // Query steps the gate judged moving, and what the flow cue did with them: moved by the query's
  // own flow, moved by the surface around it, held as still, held as unseen (the rest took the
  // network's motion).
  int64_t steps_moving = 0, steps_flow_cue = 0, steps_cue_neighbours = 0, steps_cue_still = 0, steps_cue_held = 0;
  // Query steps after which the cue's step 10. put a query back at its query point.
  int64_t steps_refound = 0;
  // Query steps whose move waited for the next step to confirm it (FlowCueOptions::confirm_after_held).
  int64_t steps_move_deferred = 0;
};

// Frames of one video as the backbone encoded them, kept for reuse: by the time-reversed pass of a
// Track call (which walks the frames the forward pass encoded), and by the Track calls of several
// trackers on the same video whose backbones agree, i.e. the same weights bit for bit and the
// same points per frame and device (a stage-2 checkpoint and the ablations trained from the same
// stage 1 freeze its backbone). An encoding depends only on the frame's cloud and the backbone,
// so a reused frame gives the same bits as encoding it again. Frames are kept until `max_bytes`
// of tensors is held; later frames are encoded on every use. One video per cache (a second
// video throws InvalidArgument); not safe for concurrent calls.
class FrameCache {
 public:
  explicit FrameCache(size_t max_bytes = kDefaultMaxBytes);
  ~FrameCache();
  FrameCache(const FrameCache&) = delete;
  FrameCache& operator=(const FrameCache&) = delete;

  static constexpr size_t kDefaultMaxBytes = size_t{1} << 30;
  size_t Bytes() const;  // tensors held
  int Frames() const;    // encodings held (a frame counts once per backbone)

 private:
  friend class Tracker;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Online tracker: streams the frames (the queries' small memory and, besides the frames' encodings
// a FrameCache keeps, two encoded frames live at a time), runs forward from each query's frame and
// time-reversed for frames before it.
class Tracker {
 public:
  explicit Tracker(const TrackOptions& options);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Queries from sequence.gt (query_frame, query_xyz). Output in the world frame; occluded =
  // occlusion probability > 0.5 (occlusion_score holds the probability).
  // `cache`: encodings shared with other calls on the same video (nullptr: a cache of this call's
  // own, for its two directions).
  Prediction Track(const Sequence& sequence, TrackStats* stats = nullptr, FrameCache* cache = nullptr);
  // One step of the network without memory or motion prior (the stage-1 scene-flow estimate):
  // the flow of every pc1 point, in pc1's frame and units. Both clouds need their colours (rgb1,
  // rgb2); each is subsampled to the config's num_points (deterministically) for the backbone,
  // while every pc1 point is a query.
  PointMatrix SceneFlow(const SceneFlowPair& pair);
  const TrackerConfig& Config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lt3d::tracker
