// The tracker network in LibTorch (tracker.md): deterministic grid subsampling and kNN, the
// PointConv / PointConvFormer point U-Net backbone with selective decoding, and the per-level
// query pipeline (query features, per-appearance point-to-patch cost volume around the warped
// query, motion prior, cross-attention fusion, coarse-to-fine flow head, occlusion head).
// Beyond tracker.md: each appearance's cost also carries a correlation read-out (QueryLevelImpl),
// and every Linear layer is initialised by InitWeights (model.cc); without them the cpu model
// learned no motion (models/cpu/README.md).
//
// Conventions: point clouds are [N,3] float tensors in one metric frame (the world frame in
// training and inference), features [N,C]. Levels are 0-based in code (level 0 = the paper's
// level 1, the input cloud); level l >= 1 is the grid subsampling of level l - 1 with voxel
// TrackerConfig::Voxel(l + 1). Relative positions entering MLPs are divided by the level's voxel
// so the layers see unit-scale inputs. Only tracker/ and its commands include this header.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "tracker/config.h"

namespace lt3d::tracker {

// ---- Deterministic geometry on CPU tensors (the result does not depend on the thread count or
// on the order of equal keys: ties are broken by point index).

struct GridSubsampleResult {
  torch::Tensor points;  // [M,3] float, voxel barycentres ordered by (kx, ky, kz)
  torch::Tensor assign;  // [N] int64, the voxel of each input point
};
GridSubsampleResult GridSubsample(const torch::Tensor& points, double voxel);

// The k nearest points of `ref` [N,3] for each row of `query` [M,3], as [M,k] int64 indices sorted
// by (distance, index). When N < k the missing slots repeat the nearest point.
// Exact: a uniform grid over `ref` searched in shells, the same neighbours as KnnBruteForce (the
// same float distances, ties to the lower index) on any thread count.
torch::Tensor Knn(const torch::Tensor& query, const torch::Tensor& ref, int k);
// The reference: every query against every point (tests and benchmarks).
torch::Tensor KnnBruteForce(const torch::Tensor& query, const torch::Tensor& ref, int k);

// Saves the global CPU random state and restores it on destruction: random draws inside its scope
// leave every later draw as it would have been.
class RandomStateGuard {
 public:
  RandomStateGuard();
  ~RandomStateGuard();
  RandomStateGuard(const RandomStateGuard&) = delete;
  RandomStateGuard& operator=(const RandomStateGuard&) = delete;

 private:
  at::Tensor saved_;
};

// ---- Layers.

// WeightNet: relative position -> per-neighbour weights (3 -> 8 -> 8 -> out, ReLU after each).
struct WeightNetImpl : torch::nn::Module {
  explicit WeightNetImpl(int out);
  torch::Tensor forward(const torch::Tensor& rel);  // [...,3] -> [...,out]
  torch::nn::Linear l1{nullptr}, l2{nullptr}, l3{nullptr};
};
TORCH_MODULE(WeightNet);

// PointConv: sum over the K neighbours of features [M,K,C] times WeightNet(rel) [M,K,mid], then
// Linear(C*mid -> out).
struct PointConvImpl : torch::nn::Module {
  PointConvImpl(int in, int out, int mid);
  torch::Tensor forward(const torch::Tensor& feats, const torch::Tensor& rel);
  WeightNet weight{nullptr};
  torch::nn::Linear linear{nullptr};
  int mid;
};
TORCH_MODULE(PointConv);

// PointConvFormer residual bottleneck block (in -> out/4 -> out). Each neighbour's features are
// scaled by a sigmoid score per head from (guidance(query) - guidance(neighbour)) plus a
// positional encoding of rel. Strided blocks (query points on a coarser level) take the
// max-pooled neighbourhood as the query's own features and shortcut.
struct PcfBlockImpl : torch::nn::Module {
  PcfBlockImpl(int in, int out, int mid, int heads, bool strided);
  // support [N,in]; nbr [M,K] into support; rel [M,K,3] (normalised). Non-strided blocks have
  // query i = support point i (M = N).
  torch::Tensor forward(const torch::Tensor& support, const torch::Tensor& nbr,
                        const torch::Tensor& rel);
  torch::nn::Linear reduce{nullptr}, expand{nullptr}, shortcut{nullptr}, guide{nullptr},
      pos{nullptr};
  PointConv conv{nullptr};
  int heads;
  bool strided;
};
TORCH_MODULE(PcfBlock);

// ---- Backbone.

// One frame through the backbone. Encoder features are computed for every point; decoder
// features of levels >= 2 (0-based) always, of levels 0 and 1 only for the points asked for when
// selective decoding is on (`touched` records which, for the compression ratio).
struct FramePyramid {
  std::vector<torch::Tensor> points;   // per level [N_l,3]
  std::vector<torch::Tensor> enc;      // per level [N_l,C_l]
  std::vector<torch::Tensor> dec;      // per level [N_l,C_l]; undefined where decoded lazily
  std::vector<torch::Tensor> knn_up;   // per level l < L-1: [N_l,K] into level l+1
  std::vector<std::vector<uint8_t>> touched;  // per level: 1 where a decoder feature was computed
};

struct BackboneImpl : torch::nn::Module {
  explicit BackboneImpl(const TrackerConfig& config);
  // points [N,3], colours [N,3] in [0,1].
  FramePyramid Encode(const torch::Tensor& points, const torch::Tensor& colours, bool selective);
  // Decoder features of level `level` at `idx` [n] (int64), computed on demand.
  torch::Tensor Decode(FramePyramid& pyramid, int level, const torch::Tensor& idx);

  TrackerConfig config;
  torch::nn::Linear stem{nullptr};
  std::vector<PcfBlock> down, same;  // down[l] for l >= 1 (index l - 1), same[l] per level
  std::vector<PointConv> up;         // up[l] for l < L-1: level l+1 -> level l
  std::vector<torch::nn::Linear> up_out;
};
TORCH_MODULE(Backbone);

// ---- Query state and per-level query pipeline.

// The tracker's memory of a batch of queries: everything it keeps between frames (no frames).
struct QueryState {
  torch::Tensor position;     // [M,3] q_T
  torch::Tensor motions;      // [M,H,3] last H level-0 motions, oldest first (zeros at start)
  // An appearance is the query feature (query_dim) followed by its correlation key (cost_dim).
  torch::Tensor appearance0;  // [M,L,D] appearance at the query frame t0
  torch::Tensor ring;         // [M,R,L,D] appearances of the last R frames (slot = T mod R)
  torch::Tensor age;          // [M] int64, T - t0
};

struct StepOutput {
  std::vector<torch::Tensor> motion;     // per level [M,3]: q_{T+1} - q_T (level 0 = final)
  std::vector<torch::Tensor> occlusion;  // per level [M] logits for frame T+1
  // Stage 2 with the static gate: [M] logit that the query moves from T to T+1 (else undefined).
  torch::Tensor moving;
};

struct QueryLevelImpl : torch::nn::Module {
  QueryLevelImpl(const TrackerConfig& config, int channels, int level);
  TrackerConfig config;
  int level;
  // Query feature: PointConv over f^D neighbours, then MLP.
  PointConv query_conv{nullptr};
  torch::nn::Linear query_mlp{nullptr};
  // Cost volume: MLP([f^q, f^D_{T+1,j}, rel_j]) summed with WeightNet(rel_j) weights.
  torch::nn::Linear cost_q{nullptr}, cost_p{nullptr}, cost_r{nullptr}, cost_2{nullptr};
  WeightNet cost_weight{nullptr};
  // Correlation read-out added to each appearance's cost: a softmax over the neighbours j of the
  // cosine similarity, times exp(corr_log_temp), between corr_p of the query's interpolated f^D
  // (its key, kept with its appearance) and corr_p(f^D_{T+1,j}); the expected rel_j under it and
  // its peak go through cost_e.
  torch::nn::Linear corr_p{nullptr}, cost_e{nullptr};
  torch::Tensor corr_log_temp;
  // Gain (starts at 0) of the current appearance's expected rel added straight to the motion.
  torch::Tensor corr_gain;
  // Stage-1 head input from the current appearance's cost volume.
  torch::nn::Linear direct1{nullptr}, direct2{nullptr};
  // Motion prior MLP + GroupNorm.
  torch::nn::Linear prior1{nullptr}, prior2{nullptr};
  torch::nn::GroupNorm prior_norm{nullptr};
  // Fusion: tokens, learnable E and query token, cross-attention decoder layers, output MLP.
  torch::nn::Linear token_proj{nullptr}, query_proj{nullptr}, fuse1{nullptr}, fuse2{nullptr};
  torch::Tensor token_e, token_query;
  std::vector<torch::nn::LayerNorm> ln_q, ln_kv, ln_ff;
  std::vector<torch::nn::Linear> att_q, att_kv, att_out, ff1, ff2;
  // Flow head and occlusion head.
  torch::nn::Linear flow1{nullptr}, flow2{nullptr}, flow_out{nullptr}, occ1{nullptr},
      occ2{nullptr};
};
TORCH_MODULE(QueryLevel);

struct TrackerNetImpl : torch::nn::Module {
  explicit TrackerNetImpl(const TrackerConfig& config);

  FramePyramid Encode(const torch::Tensor& points, const torch::Tensor& colours);
  // Fresh state for queries at `positions` [M,3] (age 0 at their first Step).
  QueryState NewState(const torch::Tensor& positions) const;
  // One frame T -> T+1 for every query in `state`; `fusion` = stage 2 (memory + motion prior).
  // Returns the per-level motions and logits and, in `next`, the state at T+1 (position moved by
  // the level-0 motion, detached). `apply_gate` (fusion with the static gate only): in `next`, a
  // query whose moving logit is <= 0 keeps its position and records a zero motion.
  StepOutput Step(FramePyramid& frame_t, FramePyramid& frame_t1, const QueryState& state,
                  bool fusion, QueryState* next, bool apply_gate = false);

  // Parameter groups: the backbone (frozen in stage 2), the stage-1 query pipeline, the fusion
  // module and the static gate (stage 2 only).
  std::vector<torch::Tensor> BackboneParameters();
  std::vector<torch::Tensor> FusionParameters();
  std::vector<torch::Tensor> HeadParameters();  // everything else

  TrackerConfig config;
  Backbone backbone{nullptr};
  std::vector<QueryLevel> levels;
  // The static gate (config.static_gate): level 0's [chat, head, motion / voxel_base, occlusion
  // logit] and the motion history / voxel_base, detached, -> query_dim / 2 -> 1 logit. Registered last and initialised from a saved copy of the global
  // random state, so a config with the gate draws the other weights exactly as one without.
  torch::nn::Linear fu_gate1{nullptr}, fu_gate2{nullptr};
  int ring_size;
};
TORCH_MODULE(TrackerNet);

// Points before / after selective decoding at each level, for one frame.
std::vector<double> CompressionRatios(const FramePyramid& pyramid);

}  // namespace lt3d::tracker
