// Training of both stages (tracker.md "Training") on synthetic kubric-like scenes rendered on
// the fly: stage 1 on frame pairs (scene-flow points + GT track queries), stage 2 on clips with
// the backbone frozen.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "synth/options.h"
#include "synth/random.h"
#include "synth/seeds.h"
#include "synth/synth.h"
#include "tracker/internal.h"

namespace lt3d::tracker {
namespace {

constexpr uint64_t kSampleSalt = 0x7472616b;  // per-step sampling streams
constexpr int kTracksPerScene = 1024;

// One rendered scene in the world frame: a cloud per frame (pair t's pc1; the last frame is the
// last pair's pc2), GT flow of every frame but the last, and the GT tracks.
struct Scene {
  std::vector<PointMatrix> xyz, rgb, flow;
  TrackSet gt;
  int NumFrames() const { return static_cast<int>(xyz.size()); }
};

PointMatrix Transform(const Rigid3& b_from_a, const PointMatrix& x_in_a) {
  PointMatrix out(x_in_a.rows(), 3);
  for (Eigen::Index i = 0; i < x_in_a.rows(); ++i) {
    out.row(i) = (b_from_a * x_in_a.row(i).transpose().cast<double>()).cast<float>().transpose();
  }
  return out;
}

Scene MakeScene(uint64_t seed, const TrackerConfig& config) {
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.seed = seed;
  options.width = config.train_width;
  options.height = config.train_height;
  options.flow_points = config.num_points;
  options.flow_drop_occluded = false;
  options.num_tracks = kTracksPerScene;
  options.render_normals = false;
  const Sequence sequence = synth::GenerateSequence(options);
  const std::vector<SceneFlowPair> pairs = synth::GenerateSceneFlowPairs(options);
  Scene scene;
  for (size_t t = 0; t < pairs.size(); ++t) {
    const Rigid3 world_from_cam = sequence.cameras[t].cam_from_world.Inverse();
    const Rigid3 world_from_next = sequence.cameras[t + 1].cam_from_world.Inverse();
    PointMatrix xyz = Transform(world_from_cam, pairs[t].pc1);
    PointMatrix target = Transform(world_from_next, pairs[t].pc1 + pairs[t].flow);
    scene.flow.push_back(target - xyz);
    scene.xyz.push_back(std::move(xyz));
    scene.rgb.push_back(pairs[t].rgb1);
  }
  scene.xyz.push_back(Transform(sequence.cameras[pairs.size()].cam_from_world.Inverse(), pairs.back().pc2));
  scene.rgb.push_back(pairs.back().rgb2);
  scene.gt = *sequence.gt;
  return scene;
}

// Random horizontal flip (mirror of world x) and isotropic scaling, applied to a copy.
struct Augment {
  float sx = 1, s = 1;
  PointMatrix Apply(const PointMatrix& p) const {
    PointMatrix out = p * s;
    out.col(0) *= sx;
    return out;
  }
  Eigen::Vector3f Apply(const Eigen::Vector3f& p) const { return {sx * s * p.x(), s * p.y(), s * p.z()}; }
};

Augment DrawAugment(const TrackerConfig& config, std::mt19937_64& rng) {
  Augment a;
  if (config.aug_flip && std::uniform_int_distribution<int>(0, 1)(rng)) a.sx = -1;
  a.s = static_cast<float>(std::uniform_real_distribution<double>(config.aug_scale_min, config.aug_scale_max)(rng));
  return a;
}

std::vector<int64_t> Sample(int64_t n, int64_t count, std::mt19937_64& rng) {
  std::vector<int64_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  count = std::min(count, n);
  for (int64_t i = 0; i < count; ++i) std::swap(idx[i], idx[std::uniform_int_distribution<int64_t>(i, n - 1)(rng)]);
  idx.resize(count);
  return idx;
}

// `count` rows of a frame's cloud for the scene-flow loss: a share `moving_fraction` of them drawn
// from the points whose GT flow exceeds `threshold` (all moving points when fewer), the rest from
// all points.
std::vector<int64_t> SampleFlowPoints(const PointMatrix& flow, int64_t count, double moving_fraction,
                                      double threshold, std::mt19937_64& rng) {
  std::vector<int64_t> moving;
  for (Eigen::Index i = 0; i < flow.rows(); ++i) {
    if (flow.row(i).norm() > threshold) moving.push_back(i);
  }
  const int64_t want_moving = std::llround(moving_fraction * static_cast<double>(count));
  std::vector<int64_t> picked;
  for (int64_t i : Sample(static_cast<int64_t>(moving.size()), want_moving, rng)) picked.push_back(moving[i]);
  for (int64_t i : Sample(flow.rows(), count - static_cast<int64_t>(picked.size()), rng)) picked.push_back(i);
  return picked;
}

torch::Tensor Rows(const PointMatrix& m, const std::vector<int64_t>& idx, const Augment& aug, bool vector) {
  PointMatrix out(idx.size(), 3);
  for (size_t i = 0; i < idx.size(); ++i) out.row(i) = m.row(idx[i]);
  return ToTensor(vector ? aug.Apply(out) : aug.Apply(out));
}

// Tracks visible (and valid) at frame t: up to `count` of them, drawn at random.
std::vector<int> VisibleTracks(const TrackSet& gt, int t, int count, std::mt19937_64& rng) {
  std::vector<int> ids;
  for (int i = 0; i < gt.num_tracks; ++i) {
    if (gt.Valid(i, t) && !gt.Occluded(i, t)) ids.push_back(i);
  }
  for (int i = 0; i < std::min<int>(count, ids.size()); ++i) {
    std::swap(ids[i], ids[std::uniform_int_distribution<int>(i, static_cast<int>(ids.size()) - 1)(rng)]);
  }
  if (static_cast<int>(ids.size()) > count) ids.resize(count);
  return ids;
}

torch::Tensor TrackXyz(const TrackSet& gt, const std::vector<int>& ids, int t, const Augment& aug) {
  PointMatrix out(ids.size(), 3);
  for (size_t i = 0; i < ids.size(); ++i) out.row(i) = aug.Apply(Eigen::Vector3f(gt.Xyz(ids[i], t))).transpose();
  return ToTensor(out);
}

torch::Tensor TrackFlag(const TrackSet& gt, const std::vector<int>& ids, int t, bool occluded) {
  std::vector<float> v(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) v[i] = occluded ? gt.Occluded(ids[i], t) : gt.Valid(ids[i], t);
  return torch::tensor(v);
}

double LevelWeight(const TrackerConfig& config, int l) { return std::pow(config.level_gamma, l); }

// Mean L1 (summed over xyz) over rows with weight > 0.
torch::Tensor MaskedL1(const torch::Tensor& pred, const torch::Tensor& target, const torch::Tensor& weight) {
  const torch::Tensor per_row = (pred - target).abs().sum(1);
  return (per_row * weight).sum() / weight.sum().clamp_min(1.0);
}

using Terms = std::map<std::string, torch::Tensor>;

void Add(Terms& terms, const std::string& name, const torch::Tensor& value) {
  terms[name] = terms.count(name) ? terms[name] + value : value;
}

// Stage 1: one frame pair; scene-flow points and track queries share one query batch.
Terms SceneFlowSample(TrackerNet& net, const Scene& scene, std::mt19937_64& rng) {
  const TrackerConfig& c = net->config;
  const int t = std::uniform_int_distribution<int>(0, scene.NumFrames() - 2)(rng);
  const Augment aug = DrawAugment(c, rng);
  const torch::Device device = net->parameters()[0].device();
  const std::vector<int64_t> all0(scene.xyz[t].rows()), all1(scene.xyz[t + 1].rows());
  auto full = [&](const PointMatrix& m) { return ToTensor(aug.Apply(m)).to(device); };
  FramePyramid f0 = net->Encode(full(scene.xyz[t]), ToTensor(scene.rgb[t]).to(device));
  FramePyramid f1 = net->Encode(full(scene.xyz[t + 1]), ToTensor(scene.rgb[t + 1]).to(device));
  const std::vector<int64_t> sf =
      SampleFlowPoints(scene.flow[t], c.sceneflow_points, c.sceneflow_moving_fraction, c.moving_threshold_m, rng);
  const torch::Tensor sf_xyz = Rows(scene.xyz[t], sf, aug, false).to(device);
  const torch::Tensor sf_flow = Rows(scene.flow[t], sf, aug, true).to(device);
  const std::vector<int> ids = VisibleTracks(scene.gt, t, c.train_queries, rng);
  const torch::Tensor q0 = TrackXyz(scene.gt, ids, t, aug).to(device);
  const torch::Tensor q1 = TrackXyz(scene.gt, ids, t + 1, aug).to(device);
  const torch::Tensor valid1 = TrackFlag(scene.gt, ids, t + 1, false).to(device);
  const int64_t n_sf = sf_xyz.size(0);
  const QueryState state = net->NewState(torch::cat({sf_xyz, q0}));
  const StepOutput out = net->Step(f0, f1, state, false, nullptr);
  Terms terms;
  for (int l = 0; l < c.NumLevels(); ++l) {
    const double w = LevelWeight(c, l);
    Add(terms, "sf", w * MaskedL1(out.motion[l].slice(0, 0, n_sf), sf_flow, torch::ones({n_sf}, sf_xyz.options())));
    Add(terms, "track", w * MaskedL1(q0 + out.motion[l].slice(0, n_sf), q1, valid1));
  }
  terms["loss"] = c.w_sceneflow * terms["sf"] + c.w_track * terms["track"];
  // Diagnostics (not optimised): level-0 track error, and that of predicting no motion at all.
  terms["track_l0"] = MaskedL1(q0 + out.motion[0].slice(0, n_sf), q1, valid1).detach();
  terms["track_static"] = MaskedL1(q0, q1, valid1);
  const torch::Tensor all_sf = torch::ones({n_sf}, sf_xyz.options());
  terms["sf_l0"] = MaskedL1(out.motion[0].slice(0, 0, n_sf), sf_flow, all_sf).detach();
  terms["sf_static"] = MaskedL1(torch::zeros_like(sf_flow), sf_flow, all_sf);
  return terms;
}

// Stage 2: one clip, autoregressive over its frames, queries at its first frame.
Terms TrackSample(TrackerNet& net, const Scene& scene, std::mt19937_64& rng) {
  const TrackerConfig& c = net->config;
  const int length = std::min(c.clip_frames, scene.NumFrames());
  const int start = std::uniform_int_distribution<int>(0, scene.NumFrames() - length)(rng);
  const bool reverse = c.aug_temporal_flip && std::uniform_int_distribution<int>(0, 1)(rng);
  const Augment aug = DrawAugment(c, rng);
  const torch::Device device = net->parameters()[0].device();
  std::vector<int> frames(length);
  for (int i = 0; i < length; ++i) frames[i] = reverse ? start + length - 1 - i : start + i;
  std::vector<FramePyramid> pyramids;
  {
    torch::NoGradGuard no_grad;
    for (int f : frames) pyramids.push_back(net->Encode(ToTensor(aug.Apply(scene.xyz[f])).to(device), ToTensor(scene.rgb[f]).to(device)));
  }
  const std::vector<int> ids = VisibleTracks(scene.gt, frames[0], c.train_queries, rng);
  const int64_t m = static_cast<int64_t>(ids.size());
  const torch::Tensor q_start = TrackXyz(scene.gt, ids, frames[0], aug).to(device);
  QueryState state = net->NewState(q_start), next;
  std::vector<torch::Tensor> positions = {q_start};
  std::vector<std::vector<torch::Tensor>> motions;  // [step][level]
  Terms terms;
  const auto zero = torch::zeros({}, q_start.options());
  terms["track_l0"] = zero;
  terms["track_static"] = zero;
  const int num_levels = c.NumLevels();
  for (int i = 0; i + 1 < length; ++i) {
    // The rollout goes through the static gate as inference does, so the motion history the gate
    // and the motion prior read has the zeros of held queries.
    const StepOutput out = net->Step(pyramids[i], pyramids[i + 1], state, true, &next, /*apply_gate=*/true);
    const torch::Tensor target = TrackXyz(scene.gt, ids, frames[i + 1], aug).to(device);
    const torch::Tensor valid = TrackFlag(scene.gt, ids, frames[i + 1], false).to(device);
    const torch::Tensor occluded = TrackFlag(scene.gt, ids, frames[i + 1], true).to(device);
    for (int l = 0; l < num_levels; ++l) {
      const double w = LevelWeight(c, l);
      Add(terms, "track", w * MaskedL1(state.position + out.motion[l], target, valid) / (length - 1));
      const torch::Tensor bce = torch::binary_cross_entropy_with_logits(out.occlusion[l], occluded, {}, {}, at::Reduction::None);
      Add(terms, "occ", w * (bce * valid).sum() / valid.sum().clamp_min(1.0) / (length - 1));
    }
    if (out.moving.defined()) {
      // The static gate: does the query move from this frame to the next (GT, both frames valid)?
      const torch::Tensor before = TrackXyz(scene.gt, ids, frames[i], aug).to(device);
      const torch::Tensor both = valid * TrackFlag(scene.gt, ids, frames[i], false).to(device);
      const torch::Tensor moves = ((target - before).norm(2, 1) > c.gate_threshold_m).to(valid.dtype());
      const torch::Tensor bce = torch::binary_cross_entropy_with_logits(out.moving, moves, {}, {}, at::Reduction::None);
      Add(terms, "gate", (bce * both).sum() / both.sum().clamp_min(1.0) / (length - 1));
      const torch::Tensor right = ((out.moving > 0).to(valid.dtype()) == moves).to(valid.dtype());
      Add(terms, "gate_acc", ((right * both).sum() / both.sum().clamp_min(1.0) / (length - 1)).detach());
      Add(terms, "gate_moving", ((moves * both).sum() / both.sum().clamp_min(1.0) / (length - 1)).detach());
    }
    terms["track_l0"] = terms["track_l0"] + MaskedL1(state.position + out.motion[0], target, valid).detach() / (length - 1);
    terms["track_static"] = terms["track_static"] + MaskedL1(q_start, target, valid) / (length - 1);
    positions.push_back(state.position + out.motion[0]);
    motions.push_back(out.motion);
    // Scene flow of this frame's points (forward clips only: the GT flow points forward).
    if (!reverse && c.w_sceneflow > 0) {
      const int f = frames[i];
      const std::vector<int64_t> sf = SampleFlowPoints(scene.flow[f], c.sceneflow_points / 4, c.sceneflow_moving_fraction,
                                                       c.moving_threshold_m, rng);
      const torch::Tensor sf_xyz = Rows(scene.xyz[f], sf, aug, false).to(device);
      const torch::Tensor sf_flow = Rows(scene.flow[f], sf, aug, true).to(device);
      const StepOutput sf_out = net->Step(pyramids[i], pyramids[i + 1], net->NewState(sf_xyz), true, nullptr);
      for (int l = 0; l < num_levels; ++l) {
        Add(terms, "sf", LevelWeight(c, l) * MaskedL1(sf_out.motion[l], sf_flow, torch::ones({sf_xyz.size(0)}, sf_xyz.options())) / (length - 1));
      }
    }
    state = next;
  }
  if (!terms.count("sf")) terms["sf"] = zero;
  // Smoothness: consecutive motions of each query, every level.
  torch::Tensor smooth = zero;
  for (size_t i = 0; i + 1 < motions.size(); ++i) {
    for (int l = 0; l < num_levels; ++l) smooth = smooth + (motions[i][l] - motions[i + 1][l]).abs().sum(1).mean();
  }
  terms["smooth"] = motions.size() > 1 ? smooth / (num_levels * (motions.size() - 1.0)) : zero;
  // Rigidity / isometry on each query's nearest queries (Dynamic 3D Gaussians style, weighted
  // by the initial distance): neighbour offsets kept from frame to frame (translation part of
  // the local rigid motion) and neighbour distances kept from the first frame.
  torch::Tensor rigid = zero, iso = zero;
  if (m > c.rigid_neighbours) {
    const torch::Tensor nbr = Knn(q_start, q_start, c.rigid_neighbours + 1).slice(1, 1).reshape({-1});
    const torch::Tensor self = torch::arange(m, nbr.options()).repeat_interleave(c.rigid_neighbours);
    auto offsets = [&](const torch::Tensor& x) { return x.index_select(0, nbr) - x.index_select(0, self); };
    const torch::Tensor off0 = offsets(q_start);
    const torch::Tensor dist0 = off0.norm(2, 1);
    const double sigma = 2 * c.voxel_base;
    const torch::Tensor weight = torch::exp(-dist0.square() / (2 * sigma * sigma));
    for (size_t i = 1; i < positions.size(); ++i) {
      const torch::Tensor off = offsets(positions[i]);
      const torch::Tensor off_prev = offsets(positions[i - 1].detach());
      rigid = rigid + (weight * (off - off_prev).norm(2, 1)).mean();
      iso = iso + (weight * ((off.norm(2, 1) - dist0).abs())).mean();
    }
    rigid = rigid / (positions.size() - 1.0);
    iso = iso / (positions.size() - 1.0);
  }
  terms["rigid"] = rigid;
  terms["iso"] = iso;
  terms["loss"] = c.w_sceneflow * terms["sf"] + c.w_track * terms["track"] + c.w_smooth * terms["smooth"] +
                  c.w_rigid * rigid + c.w_iso * iso + c.w_occlusion * terms["occ"];
  if (terms.count("gate")) terms["loss"] = terms["loss"] + c.w_gate * terms["gate"];
  return terms;
}

// Validation: stage 1 = mean flow end-point error of sampled points over a few pairs per scene,
// over all points and over the moving ones, each beside the error of predicting no motion;
// stage 2 = mean 3D error over valid frames of a clip from frame 0 (tracker, chaining, and a
// query that never moves).
nlohmann::json Validate(TrackerNet& net, bool stage2, int scenes) {
  torch::NoGradGuard no_grad;
  const TrackerConfig& c = net->config;
  const torch::Device device = net->parameters()[0].device();
  double sum = 0, sum_chain = 0, sum_gated = 0, sum_static = 0, sum_moving = 0, sum_moving_static = 0;
  int64_t count = 0, count_moving = 0;
  for (int s = 0; s < scenes; ++s) {
    const Scene scene = MakeScene(synth::kValSeedBase + s, c);
    std::mt19937_64 rng(synth::DeriveSeed(s, kSampleSalt, 1u << 30));
    std::vector<FramePyramid> pyr;
    const int length = stage2 ? std::min(c.clip_frames * 2, scene.NumFrames()) : scene.NumFrames();
    for (int f = 0; f < length; ++f) pyr.push_back(net->Encode(ToTensor(scene.xyz[f]).to(device), ToTensor(scene.rgb[f]).to(device)));
    if (!stage2) {
      for (int f = 0; f + 1 < length; f += 4) {
        const std::vector<int64_t> sf = Sample(scene.xyz[f].rows(), 512, rng);
        const StepOutput out = net->Step(pyr[f], pyr[f + 1], net->NewState(Rows(scene.xyz[f], sf, Augment{}, false).to(device)), false, nullptr);
        const torch::Tensor gt_flow = Rows(scene.flow[f], sf, Augment{}, true).to(device);
        const torch::Tensor error = (out.motion[0] - gt_flow).norm(2, 1);
        const torch::Tensor magnitude = gt_flow.norm(2, 1);
        const torch::Tensor moving = (magnitude > c.moving_threshold_m).to(error.dtype());
        sum += error.sum().item<double>();
        sum_static += magnitude.sum().item<double>();
        sum_moving += (error * moving).sum().item<double>();
        sum_moving_static += (magnitude * moving).sum().item<double>();
        count += static_cast<int64_t>(sf.size());
        count_moving += static_cast<int64_t>(moving.sum().item<double>());
      }
      continue;
    }
    const std::vector<int> ids = VisibleTracks(scene.gt, 0, 256, rng);
    const torch::Tensor start = TrackXyz(scene.gt, ids, 0, Augment{}).to(device);
    // mode 0: fusion, every motion applied; 1: chaining (stage 1); 2: fusion through the static gate.
    for (int mode = 0; mode < (net->fu_gate1 ? 3 : 2); ++mode) {
      QueryState state = net->NewState(start), next;
      for (int f = 0; f + 1 < length; ++f) {
        net->Step(pyr[f], pyr[f + 1], state, mode != 1, &next, mode == 2);
        state = next;
        const torch::Tensor target = TrackXyz(scene.gt, ids, f + 1, Augment{}).to(device);
        const torch::Tensor valid = TrackFlag(scene.gt, ids, f + 1, false).to(device);
        const double e = ((state.position - target).norm(2, 1) * valid).sum().item<double>();
        (mode == 0 ? sum : mode == 1 ? sum_chain : sum_gated) += e;
        if (mode == 0) {
          count += static_cast<int64_t>(valid.sum().item<double>());
          sum_static += ((start - target).norm(2, 1) * valid).sum().item<double>();
        }
      }
    }
  }
  auto mean = [](double total, int64_t n) { return n ? total / static_cast<double>(n) : 0.0; };
  nlohmann::json json;
  json["scenes"] = scenes;
  if (stage2) {
    json["track_error_m"] = mean(sum, count);
    json["chain_track_error_m"] = mean(sum_chain, count);
    if (net->fu_gate1) json["gated_track_error_m"] = mean(sum_gated, count);
    json["static_track_error_m"] = mean(sum_static, count);
  } else {
    json["flow_epe_m"] = mean(sum, count);
    json["static_flow_epe_m"] = mean(sum_static, count);
    json["moving_flow_epe_m"] = mean(sum_moving, count_moving);
    json["moving_static_flow_epe_m"] = mean(sum_moving_static, count_moving);
    json["moving_points"] = count_moving;
  }
  return json;
}

nlohmann::json ReadJsonOr(const std::filesystem::path& path, nlohmann::json fallback) {
  if (!std::filesystem::exists(path)) return fallback;
  try {
    return nlohmann::json::parse(ReadFileBytes(path));
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(fmt::format("{}: not valid JSON ({})", path.string(), e.what()));
  }
}

}  // namespace

void Ablations::ApplyTo(TrackerConfig& config) const {
  if (single_appearance) config.multi_appearance = false;
  if (no_motion_prior) config.use_motion_prior = false;
  if (no_smoothness) config.w_smooth = 0;
  if (full_decoding) config.selective_decoding = false;
  if (no_static_gate) config.static_gate = false;
}

void TrainOptions::Validate() const {
  LT3D_CHECK_INPUT(stage == "sceneflow" || stage == "track", InvalidArgument,
                   "train: --stage must be 'sceneflow' or 'track', not '{}'", stage);
  LT3D_CHECK_INPUT(!out_dir.empty(), InvalidArgument, "train: --out is required");
  LT3D_CHECK_INPUT(steps >= -1, InvalidArgument, "train: --steps must be >= 0");
  LT3D_CHECK_INPUT(val_scenes >= 0 && log_every >= 1 && checkpoint_every >= 1 && scene_pool >= 0, InvalidArgument,
                   "train: val_scenes >= 0, log_every >= 1, checkpoint_every >= 1 and scene_pool >= 0 expected");
  LT3D_CHECK_INPUT(dist_timeout_s >= 1, InvalidArgument, "train: --dist-timeout must be >= 1 s, not {}", dist_timeout_s);
  LT3D_CHECK_INPUT(!distributed.Active() || device == "cpu", InvalidArgument,
                   "train: distributed training (world size {}) runs on the CPU with ProcessGroupGloo; ProcessGroupNCCL "
                   "needs a LibTorch build with CUDA, which lt3d does not use yet (--device cpu)",
                   distributed.world_size);
  config.Validate();
}

TrainSummary Train(const TrainOptions& options) {
  options.Validate();
  SetUpCpuThread(NumThreads());
  // Joined before anything is written, so a failed rendezvous leaves no file behind.
  std::unique_ptr<DataParallel> group;
  if (options.distributed.Active()) {
    group = std::make_unique<DataParallel>(options.distributed, std::chrono::seconds(options.dist_timeout_s));
  }
  const int rank = options.distributed.rank, world = options.distributed.world_size;
  const bool writer = rank == 0;  // of config.json, checkpoints, sidecars, the log and progress lines
  const bool stage2 = options.stage == "track";
  const auto& dir = options.out_dir;
  std::filesystem::create_directories(dir);
  TrackerConfig config = options.config;
  const auto config_path = dir / "config.json";
  const auto init = options.init.empty() ? dir / "sceneflow.pt" : options.init;
  const bool init_elsewhere = stage2 && !options.resume &&
                              std::filesystem::weakly_canonical(init.parent_path()) != std::filesystem::weakly_canonical(dir);
  if (init_elsewhere) {
    const auto init_config = init.parent_path() / "config.json";
    LT3D_CHECK_INPUT(std::filesystem::exists(init_config), IoError, "train: {} missing (the config of --init {})",
                     init_config.string(), init.string());
    config = ReadFolderConfig(init.parent_path());
    options.ablations.ApplyTo(config);
    if (writer) WriteFileAtomic(config_path, config.ToJson().dump(2) + "\n");
  } else if (stage2 || options.resume) {
    LT3D_CHECK_INPUT(std::filesystem::exists(config_path), IoError,
                     "train: {} missing (stage 'track' and --resume continue an existing folder)", config_path.string());
    LT3D_CHECK_INPUT(!options.ablations.Any() || options.resume, InvalidArgument,
                     "train: ablation switches for stage 'track' need --init STAGE1.pt and a new --out folder "
                     "(they would change the config of {})", config_path.string());
    config = ReadFolderConfig(dir);
  } else {
    options.ablations.ApplyTo(config);
    if (writer) WriteFileAtomic(config_path, config.ToJson().dump(2) + "\n");
  }
  LT3D_CHECK_INPUT(config.batch >= world, InvalidArgument,
                   "train: batch {} (the global batch of a step) is smaller than the world size {}: every rank needs "
                   "a sample (a config with batch >= the number of ranks)", config.batch, world);
  const int total_steps = options.steps >= 0 ? options.steps : (stage2 ? config.track_steps : config.sceneflow_steps);
  torch::manual_seed(options.seed);
  const torch::Device device = PickDevice(options.device);
  TrackerNet net(config);
  net->to(device);
  const auto model_path = dir / (options.stage + ".pt");
  const auto optim_path = dir / (options.stage + "_optimizer.pt");
  const auto sidecar_path = dir / (options.stage + ".json");
  const auto log_path = dir / "train_log.json";
  int step = 0;
  double last_loss = 0;
  nlohmann::json log = ReadJsonOr(log_path, nlohmann::json::object());
  if (options.resume && std::filesystem::exists(model_path)) {
    LoadModule(net, model_path);
    const nlohmann::json sidecar = ReadJsonOr(sidecar_path, nlohmann::json::object());
    step = sidecar.value("step", 0);
    last_loss = sidecar.value("last_loss", 0.0);
  } else if (stage2) {
    LT3D_CHECK_INPUT(std::filesystem::exists(init), IoError, "train: stage 'track' needs {} (run stage 'sceneflow' first)", init.string());
    LoadModule(net, init, /*allow_missing_gate=*/true);
  }
  if (!options.resume || !log.contains(options.stage)) log[options.stage] = nlohmann::json::array();
  std::vector<torch::Tensor> params;
  if (stage2) {
    for (auto& p : net->BackboneParameters()) p.set_requires_grad(false);
    params = net->HeadParameters();
    for (auto& p : net->FusionParameters()) params.push_back(p);
  } else {
    params = net->parameters();
  }
  torch::optim::Adam optimizer(params, torch::optim::AdamOptions(config.lr).weight_decay(config.weight_decay));
  if (options.resume && std::filesystem::exists(optim_path)) torch::load(optimizer, optim_path.string());
  if (group) {
    // Every rank starts from rank 0's weights, at rank 0's step (each read the shared folder).
    std::vector<torch::Tensor> state = net->parameters();
    for (const auto& b : net->buffers()) state.push_back(b);
    group->Broadcast(state, "the broadcast of rank 0's initial weights");
    std::vector<torch::Tensor> rank0_step = {torch::full({1}, static_cast<double>(step), torch::kFloat64)};
    group->Broadcast(rank0_step, "the broadcast of rank 0's step");
    const int root_step = static_cast<int>(rank0_step[0].item<double>());
    LT3D_CHECK_INPUT(root_step == step, IoError,
                     "train: rank {} of {} read step {} from {}, rank 0 step {}: every rank must see the same "
                     "checkpoint folder (a shared filesystem)", rank, world, step, sidecar_path.string(), root_step);
  }

  auto save = [&](double loss, const nlohmann::json& validation) {
    SaveModule(net, model_path);
    {
      AtomicFile file(optim_path);
      torch::save(optimizer, file.TempPath().string());
      file.Commit();
    }
    nlohmann::json sidecar;
    sidecar["stage"] = options.stage;
    sidecar["config"] = config.ToJson();
    sidecar["data_seed"] = options.seed;
    sidecar["train_seed_base"] = synth::kTrainSeedBase;
    sidecar["step"] = step;
    if (world > 1) sidecar["world_size"] = world;
    if (options.scene_pool > 0) sidecar["scene_pool"] = options.scene_pool;
    sidecar["last_loss"] = loss;
    if (!validation.is_null()) sidecar["validation"] = validation;
    WriteFileAtomic(sidecar_path, sidecar.dump(2) + "\n");
    WriteFileAtomic(log_path, log.dump(1) + "\n");
  };

  std::unique_ptr<Scene> scene;
  int64_t scene_index = -1;
  const auto start = std::chrono::steady_clock::now();
  auto window_start = start;
  int window_samples = 0;
  std::map<std::string, double> window_terms;
  net->train();
  while (step < total_steps) {
    const double lr = config.lr * std::pow(config.lr_decay, step / config.lr_decay_steps);
    for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    optimizer.zero_grad();
    for (int b = rank; b < config.batch; b += world) {
      const int64_t sample = static_cast<int64_t>(step) * config.batch + b;
      int64_t index = sample / config.samples_per_scene;
      if (options.scene_pool > 0) index %= options.scene_pool;
      if (index != scene_index) {
        const uint64_t seed = synth::kTrainSeedBase + (options.seed * 100003u + static_cast<uint64_t>(index)) % synth::kValSeedBase;
        scene = std::make_unique<Scene>(MakeScene(seed, config));
        scene_index = index;
      }
      std::mt19937_64 rng(synth::DeriveSeed(options.seed, kSampleSalt, static_cast<uint64_t>(sample)));
      Terms terms = stage2 ? TrackSample(net, *scene, rng) : SceneFlowSample(net, *scene, rng);
      (terms["loss"] / config.batch).backward();
      for (const auto& [name, value] : terms) window_terms[name] += value.item<double>() / config.batch;
      ++window_samples;
    }
    if (group) group->SumGradients(params, fmt::format("the gradient all-reduce of step {}", step + 1));
    optimizer.step();
    ++step;
    if (step % options.log_every == 0 || step == total_steps) {
      if (group) {
        // The window's terms and samples over every rank (the names are the same on each).
        std::vector<double> values = {static_cast<double>(window_samples)};
        for (const auto& [name, value] : window_terms) values.push_back(value);
        torch::Tensor sums = torch::tensor(values, torch::kFloat64);
        group->SumInPlace(sums, fmt::format("the loss all-reduce of step {}", step));
        window_samples = static_cast<int>(sums[0].item<double>());
        int64_t i = 1;
        for (auto& entry : window_terms) entry.second = sums[i++].item<double>();
      }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - window_start).count();
      const int steps_in_window = window_samples / config.batch;
      nlohmann::json entry;
      entry["step"] = step;
      entry["lr"] = lr;
      std::string terms_text;
      for (const auto& [name, value] : window_terms) {
        entry[name] = value / steps_in_window;
        if (name != "loss") terms_text += fmt::format(" {} {:.4f}", name, value / steps_in_window);
      }
      last_loss = window_terms["loss"] / steps_in_window;
      entry["samples_per_s"] = window_samples / seconds;
      entry["elapsed_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      log[options.stage].push_back(entry);
      if (writer && !IsQuiet()) {
        std::fprintf(stderr, "[train %s] step %d/%d loss %.4f (%s) %.2f samples/s lr %.1e\n", options.stage.c_str(), step,
                     total_steps, last_loss, terms_text.c_str() + 1, window_samples / seconds, lr);
      }
      window_terms.clear();
      window_samples = 0;
      window_start = std::chrono::steady_clock::now();
    }
    if (writer && step % options.checkpoint_every == 0 && step < total_steps) save(last_loss, nullptr);
  }
  net->eval();
  nlohmann::json validation =
      writer && options.val_scenes > 0 ? Validate(net, stage2, options.val_scenes) : nlohmann::json();
  if (!IsQuiet() && !validation.is_null()) std::fprintf(stderr, "[train %s] validation %s\n", options.stage.c_str(), validation.dump().c_str());
  if (writer) save(last_loss, validation);
  TrainSummary summary;
  summary.steps = step;
  summary.last_loss = last_loss;
  if (!validation.is_null()) summary.val_error_m = validation.value(stage2 ? "track_error_m" : "flow_epe_m", 0.0);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.checkpoint = model_path;
  summary.rank = rank;
  summary.world_size = world;
  return summary;
}

}  // namespace lt3d::tracker
