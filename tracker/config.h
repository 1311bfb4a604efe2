// Configuration of the 3D tracker (tracker.md): backbone sizes, query/fusion sizes, training
// schedule, loss weights and the paper's ablation switches. Two presets: `cpu` (a small model
// that trains in minutes on 2 cores; the shipped models/cpu checkpoint) and `paper` (60k points,
// 16-frame clips, batch 8). Distances are metres in the point clouds' (world) frame.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lt3d::tracker {

struct TrackerConfig {
  std::string name = "cpu";

  // Point clouds: points per frame (a deterministic subset of the back-projected pixels) and the
  // grid-subsampling voxel of level l (l = 2..L) = voxel_base * 2^(l-1); level 1 is the cloud.
  int num_points = 2048;
  double voxel_base = 0.1;
  std::vector<int> channels = {16, 32, 64, 128};  // one per level, densest first
  int k = 16;                                      // neighbours in every kNN
  int weight_mid = 16;                             // WeightNet 3 -> 8 -> 8 -> weight_mid
  int pcf_heads = 4;                               // PointConvFormer attention heads

  // Query features, cost volume, motion prior and fusion.
  int query_dim = 64;
  int cost_dim = 64;
  int motion_history = 4;        // M past motions in the motion prior
  int fusion_layers = 2;
  int fusion_heads = 4;
  std::vector<int> memory_offsets = {6, 2};  // appearances at t0, T-6, T-2, T
  bool selective_decoding = true;            // levels 1 and 2

  // Ablation switches (paper Table "ablation").
  bool multi_appearance = true;  // false: only the current frame's appearance
  bool use_motion_prior = true;

  // Beyond the paper (models/cpu/README.md, "The static gate"): a stage-2 head that decides, per
  // query and frame, whether the query moves in the world frame from T to T+1; at inference a
  // query judged static keeps its position exactly, so static points do not drift by a fraction of
  // the cloud's spacing each frame. Trained with BCE against GT motion > gate_threshold_m (weight
  // w_gate); the flow itself is trained as before. false (`--no-static-gate`): the paper's design.
  bool static_gate = true;
  double gate_threshold_m = 0.005;
  double w_gate = 1.0;
  // Beyond the paper: passes of the coarse-to-fine query pipeline per frame. Pass i > 1 starts
  // from the final motion of pass i - 1 (detached) and re-reads every level's cost volume around
  // the query warped by it, so a motion larger than a level's neighbourhood is resolved in steps
  // (as iterative 2D trackers do). 1: the paper's design (one pass).
  int refine_iterations = 1;

  // Training data: synthetic kubric-like videos rendered at this size.
  int train_width = 256;
  int train_height = 256;
  int clip_frames = 6;           // stage 2 clip length
  int batch = 1;                 // samples per optimiser step
  int train_queries = 128;       // GT track queries per sample
  int sceneflow_points = 256;    // scene points supervised with GT flow per pair
  // Share of those drawn from the points that move (GT flow > moving_threshold_m), when a frame
  // has any: in the world frame most of a scene is static, and an L1 loss over uniformly drawn
  // points is minimised by predicting no motion at all (what the first cpu model learned).
  double sceneflow_moving_fraction = 0.5;
  double moving_threshold_m = 0.01;
  int samples_per_scene = 8;     // samples drawn from one generated scene before the next

  // Optimiser: Adam, lr decayed by lr_decay every lr_decay_steps.
  double lr = 1e-3;
  double weight_decay = 1e-4;
  int lr_decay_steps = 600;
  double lr_decay = 0.5;
  // Default lengths of the cpu preset (models/cpu/README.md has the measured wall time).
  int sceneflow_steps = 1500;  // stage 1
  int track_steps = 300;       // stage 2

  // Loss weights. level_gamma weights level l by level_gamma^(l-1).
  double w_sceneflow = 2.0;
  double w_track = 1.0;
  double w_smooth = 0.3;
  double w_rigid = 0.2;
  double w_iso = 0.2;
  double w_occlusion = 1.0;
  double level_gamma = 0.8;
  int rigid_neighbours = 4;

  // Augmentation.
  bool aug_flip = true;          // random horizontal flip (x -> -x in the camera frame)
  double aug_scale_min = 0.9;    // random isotropic coordinate scaling
  double aug_scale_max = 1.1;
  bool aug_temporal_flip = true;  // stage 2: play the clip backwards

  int NumLevels() const { return static_cast<int>(channels.size()); }
  double Voxel(int level) const;  // level >= 2 (1-based)

  // Throws InvalidArgument naming the first field outside its domain.
  void Validate() const;
  nlohmann::json ToJson() const;
  // Missing fields keep their defaults; unknown fields are an error.
  static TrackerConfig FromJson(const nlohmann::json& json);
  // "cpu" or "paper"; anything else is read as a JSON file.
  static TrackerConfig Load(const std::string& preset_or_file);
  static TrackerConfig Preset(const std::string& name);
};

}  // namespace lt3d::tracker
