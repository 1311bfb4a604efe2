// Online inference (tracker.md "Inference") and the helpers shared with training.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "synth/random.h"
#include "tracker/flow_cue.h"
#include "tracker/internal.h"

#ifndef LT3D_MODELS_DIR
#define LT3D_MODELS_DIR "models"
#endif

namespace lt3d::tracker {

torch::Tensor ToTensor(const PointMatrix& points) {
  return torch::from_blob(const_cast<float*>(points.data()), {points.rows(), 3}, torch::kFloat).clone();
}

torch::Device PickDevice(const std::string& name) {
  if (name == "cpu") return torch::Device(torch::kCPU);
  LT3D_CHECK_INPUT(name == "cuda", InvalidArgument, "--device must be 'cpu' or 'cuda', not '{}'", name);
  LT3D_CHECK_INPUT(torch::cuda::is_available(), InvalidArgument,
                   "--device cuda: this LibTorch build has no CUDA support or sees no GPU (use --device cpu)");
  return torch::Device(torch::kCUDA);
}

TrackerConfig ReadFolderConfig(const std::filesystem::path& dir) {
  return TrackerConfig::Load((dir / "config.json").string());
}

void SetUpCpuThread(int threads) {
  SingleThreadedBlas();
  if (threads > 0) torch::set_num_threads(threads);
  at::globalContext().setFlushDenormal(true);
}

void SaveModule(const TrackerNet& net, const std::filesystem::path& path) {
  AtomicFile file(path);
  try {
    torch::save(net, file.TempPath().string());
  } catch (const c10::Error& e) {
    throw IoError(fmt::format("{}: cannot write the checkpoint ({})", path.string(), e.what_without_backtrace()));
  }
  file.Commit();
}

void LoadModule(TrackerNet& net, const std::filesystem::path& path, bool allow_missing_gate) {
  LT3D_CHECK_INPUT(std::filesystem::is_regular_file(path), IoError, "checkpoint {}: no such file", path.string());
  try {
    torch::load(net, path.string());
    return;
  } catch (const c10::Error& e) {
    if (!allow_missing_gate || !net->fu_gate1) {
      throw FormatError(fmt::format("checkpoint {}: not a checkpoint of this model and config ({}){}", path.string(),
                                    e.what_without_backtrace(),
                                    net->fu_gate1 ? "; a checkpoint trained without the static gate needs "
                                                    "\"static_gate\": false in its config.json, or retraining of stage 2"
                                                  : ""));
    }
  }
  // The same weights without the gate: load them into a gate-less twin and copy them over by name.
  TrackerConfig plain = net->config;
  plain.static_gate = false;
  const RandomStateGuard keep_draws;
  TrackerNet twin(plain);
  try {
    torch::load(twin, path.string());
  } catch (const c10::Error& e) {
    throw FormatError(fmt::format("checkpoint {}: not a checkpoint of this model and config ({})", path.string(),
                                  e.what_without_backtrace()));
  }
  torch::NoGradGuard no_grad;
  auto target = net->named_parameters();
  for (const auto& item : twin->named_parameters()) target[item.key()].copy_(item.value());
  auto target_buffers = net->named_buffers();
  for (const auto& item : twin->named_buffers()) target_buffers[item.key()].copy_(item.value());
}

namespace {

// Keeps `count` of the ascending `items` (all of them when count <= 0 or there are no more), drawn
// with `seed`, in ascending order.
template <typename T>
void KeepRandomSubset(std::vector<T>& items, int64_t count, uint64_t seed) {
  if (count <= 0 || static_cast<int64_t>(items.size()) <= count) return;
  std::mt19937_64 rng(seed);
  for (int64_t i = 0; i < count; ++i) {
    std::swap(items[i], items[std::uniform_int_distribution<size_t>(i, items.size() - 1)(rng)]);
  }
  items.resize(count);
  std::sort(items.begin(), items.end());
}

}  // namespace

FrameCloud MakeFrameCloud(const FrameData& frame, const Camera& camera, int num_points, uint64_t seed) {
  LT3D_CHECK_INPUT(frame.depth.type() == CV_32FC1 && frame.rgb.type() == CV_8UC3 && frame.depth.size() == frame.rgb.size(),
                   InvalidArgument, "frame cloud: expected CV_32FC1 depth and CV_8UC3 rgb of the same size");
  std::vector<int> pixels;
  const int width = frame.depth.cols;
  for (int v = 0; v < frame.depth.rows; ++v) {
    const float* row = frame.depth.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      if (std::isfinite(row[u]) && row[u] > 0) pixels.push_back(v * width + u);
    }
  }
  KeepRandomSubset(pixels, num_points, seed);
  const Rigid3 world_from_cam = camera.cam_from_world.Inverse();
  FrameCloud cloud;
  cloud.xyz.resize(pixels.size(), 3);
  cloud.rgb.resize(pixels.size(), 3);
  for (size_t i = 0; i < pixels.size(); ++i) {
    const int u = pixels[i] % width, v = pixels[i] / width;
    const Eigen::Vector3d x_in_cam = camera.intrinsics.Unproject(u, v, frame.depth.at<float>(v, u));
    cloud.xyz.row(i) = (world_from_cam * x_in_cam).cast<float>().transpose();
    const cv::Vec3b c = frame.rgb.at<cv::Vec3b>(v, u);
    cloud.rgb.row(i) << c[0] / 255.f, c[1] / 255.f, c[2] / 255.f;
  }
  return cloud;
}

namespace {

// The queries of `moving` (gate logits > 0) that the cue proposes a position for move there from
// `before` (frame `from`), in place of the network's motion (`moved`'s position and last motion),
// unless the proposal is farther than FlowCueOptions::max_disagreement_m from the network's; those
// the cue finds still, and (FlowCueOptions::hold_unseen) those it cannot see, stay at `before`.
// With `confirm` (rows of `moved` are the tracks `active`), a track long held moves only when the
// next step confirms the move (MoveConfirmer).
void ApplyFlowCue(FlowCue& cue, int from, int to, const torch::Tensor& before, const torch::Tensor& moving,
                  QueryState* moved, TrackStats* counts, MoveConfirmer* confirm = nullptr,
                  const std::vector<int64_t>* active = nullptr) {
  const torch::Tensor is_moving = (moving > 0).to(torch::kCPU).contiguous();
  const bool* m = is_moving.data_ptr<bool>();
  const int64_t count = is_moving.size(0);
  std::vector<int64_t> rows;
  for (int64_t a = 0; a < count; ++a) {
    if (m[a]) {
      rows.push_back(a);
    } else if (confirm != nullptr) {
      confirm->Drop(static_cast<int>((*active)[a]));  // the gate's hold takes no proposal
    }
  }
  counts->steps_moving += static_cast<int64_t>(rows.size());
  if (rows.empty()) return;
  const torch::Tensor start = before.to(torch::kCPU).contiguous();
  const float* x0 = start.data_ptr<float>();
  std::vector<float> xyz(3 * rows.size()), proposed(3 * rows.size());
  for (size_t r = 0; r < rows.size(); ++r) std::copy(x0 + 3 * rows[r], x0 + 3 * rows[r] + 3, xyz.begin() + 3 * r);
  const bool confirming = confirm != nullptr && confirm->After() > 0;
  if (confirming) {
    for (size_t r = 0; r < rows.size(); ++r) {
      const auto i = static_cast<int>((*active)[rows[r]]);
      std::copy_n(confirm->From(i, &xyz[3 * r]), 3, &xyz[3 * r]);
    }
  }
  std::vector<CueKind> kind(rows.size(), CueKind::kNone);
  cue.Propose(from, to, xyz.data(), static_cast<int64_t>(rows.size()), proposed.data(), kind.data());
  torch::Tensor position = moved->position.to(torch::kCPU).clone();
  torch::Tensor motions = moved->motions.to(torch::kCPU).clone();  // [M,H,3], the applied motion last
  float* p = position.data_ptr<float>();
  float* v = motions.data_ptr<float>();
  const int64_t h = motions.size(1);
  const FlowCueOptions& options = cue.Options();
  const double max_diff = options.max_disagreement_m;
  for (size_t r = 0; r < rows.size(); ++r) {
    const int64_t a = rows[r];
    const int track = confirming ? static_cast<int>((*active)[a]) : -1;
    const bool hold = kind[r] == CueKind::kStill || (kind[r] == CueKind::kUnseen && options.hold_unseen);
    if (hold) {
      if (confirming) confirm->Drop(track);
      ++(kind[r] == CueKind::kStill ? counts->steps_cue_still : counts->steps_cue_held);
      for (int c = 0; c < 3; ++c) {
        p[3 * a + c] = x0[3 * a + c];
        v[(a * h + h - 1) * 3 + c] = 0.f;
      }
      continue;
    }
    const bool proposes = kind[r] == CueKind::kFlow || kind[r] == CueKind::kNeighbours;
    double diff2 = 0;
    for (int c = 0; c < 3 && proposes; ++c) diff2 += std::pow(proposed[3 * r + c] - p[3 * a + c], 2);
    if (!proposes || diff2 > max_diff * max_diff) {
      if (confirming) confirm->Drop(track);
      continue;
    }
    if (confirming && !confirm->Take(track, &proposed[3 * r])) {
      ++counts->steps_move_deferred;  // held; the move waits for the next step
      for (int c = 0; c < 3; ++c) {
        p[3 * a + c] = x0[3 * a + c];
        v[(a * h + h - 1) * 3 + c] = 0.f;
      }
      continue;
    }
    ++(kind[r] == CueKind::kFlow ? counts->steps_flow_cue : counts->steps_cue_neighbours);
    for (int c = 0; c < 3; ++c) {
      p[3 * a + c] = proposed[3 * r + c];
      v[(a * h + h - 1) * 3 + c] = proposed[3 * r + c] - x0[3 * a + c];
    }
  }
  moved->position = position.to(moved->position.device());
  moved->motions = motions.to(moved->motions.device());
}

// Flow-cue step 10. (tracker/flow_cue.h) at frame t for the `active` queries (rows of `moved`):
// those back at their query point go there, their last motion zero.
void RefindQueries(FlowCue& cue, int t, const TrackSet& gt, const std::vector<int64_t>& active,
                   const std::vector<float>& appearance, QueryState* moved, TrackStats* counts) {
  torch::Tensor position = moved->position.to(torch::kCPU).contiguous().clone();
  float* p = position.data_ptr<float>();
  const auto m = static_cast<int64_t>(active.size());
  const int size = cue.PatchSize();
  std::vector<float> query(3 * m), first(static_cast<size_t>(m) * size);
  for (int64_t a = 0; a < m; ++a) {
    std::copy_n(&gt.query_xyz[3 * active[a]], 3, query.data() + 3 * a);
    std::copy_n(appearance.data() + active[a] * size, size, first.data() + a * size);
  }
  std::vector<uint8_t> refound(m);
  cue.Refind(t, query.data(), p, first.data(), m, refound.data());
  if (std::none_of(refound.begin(), refound.end(), [](uint8_t r) { return r != 0; })) return;
  torch::Tensor motions = moved->motions.to(torch::kCPU).contiguous().clone();
  float* v = motions.data_ptr<float>();
  const int64_t h = motions.size(1);
  for (int64_t a = 0; a < m; ++a) {
    if (!refound[a]) continue;
    ++counts->steps_refound;
    for (int c = 0; c < 3; ++c) {
      p[3 * a + c] = query[3 * a + c];
      v[(a * h + h - 1) * 3 + c] = 0.f;
    }
  }
  moved->position = position.to(moved->position.device());
  moved->motions = motions.to(moved->motions.device());
}

}  // namespace

std::filesystem::path DefaultCheckpoint() { return std::filesystem::path(LT3D_MODELS_DIR) / "cpu" / "track.pt"; }

namespace {

// FNV-1a over bytes, continued from `hash`.
uint64_t Fnv1a(const void* data, size_t size, uint64_t hash) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 0x100000001b3ULL;
  return hash;
}

uint64_t FnvString(const std::string& text, uint64_t hash) { return Fnv1a(text.data(), text.size() + 1, hash); }

// What an encoding depends on besides the frame: the backbone's tensors (names, shapes, bytes),
// the settings Encode reads and the cloud's size, and the device.
uint64_t BackboneKey(TrackerNet& net, const torch::Device& device) {
  const TrackerConfig& c = net->config;
  uint64_t hash = 0xcbf29ce484222325ULL;
  hash = FnvString(fmt::format("{} k{} voxel{} heads{} mid{} points{} selective{} {}", fmt::join(c.channels, ","), c.k,
                               c.voxel_base, c.pcf_heads, c.weight_mid, c.num_points, c.selective_decoding ? 1 : 0,
                               device.str()),
                   hash);
  auto add = [&](const std::string& name, const torch::Tensor& value) {
    const torch::Tensor t = value.detach().to(torch::kCPU).contiguous();
    hash = FnvString(name, hash);
    const std::vector<int64_t> sizes(t.sizes().begin(), t.sizes().end());
    hash = Fnv1a(sizes.data(), sizes.size() * sizeof(int64_t), hash);
    hash = FnvString(std::string(t.dtype().name()), hash);
    hash = Fnv1a(t.data_ptr(), t.numel() * t.element_size(), hash);
  };
  for (const auto& item : net->backbone->named_parameters()) add(item.key(), item.value());
  for (const auto& item : net->backbone->named_buffers()) add(item.key(), item.value());
  return hash;
}

size_t TensorBytes(const torch::Tensor& t) { return t.defined() ? static_cast<size_t>(t.numel() * t.element_size()) : 0; }

size_t PyramidBytes(const FramePyramid& p) {
  size_t bytes = 0;
  for (const auto* list : {&p.points, &p.enc, &p.dec, &p.knn_up}) {
    for (const auto& t : *list) bytes += TensorBytes(t);
  }
  for (const auto& touched : p.touched) bytes += touched.size();
  return bytes;
}

}  // namespace

struct FrameCache::Impl {
  size_t max_bytes = 0, bytes = 0;
  std::string video;  // the video of the first call ("" before it)
  int num_frames = -1;
  // (backbone key, frame) -> the encoding as Encode returned it (its `touched` marks included).
  std::map<std::pair<uint64_t, int>, FramePyramid> frames;
  FlowStore flows;  // the 2D-flow cue's flow fields (not counted in `bytes`: their own budget)
};

FrameCache::FrameCache(size_t max_bytes) : impl_(std::make_unique<Impl>()) { impl_->max_bytes = max_bytes; }
FrameCache::~FrameCache() = default;
size_t FrameCache::Bytes() const { return impl_->bytes; }
int FrameCache::Frames() const { return static_cast<int>(impl_->frames.size()); }

struct Tracker::Impl {
  TrackOptions options;
  TrackerConfig config;
  TrackerNet net{nullptr};
  torch::Device device{torch::kCPU};
  uint64_t backbone_key = 0;
};

Tracker::Tracker(const TrackOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  const auto checkpoint = options.checkpoint.empty() ? DefaultCheckpoint() : options.checkpoint;
  impl_->config = ReadFolderConfig(checkpoint.parent_path());
  if (options.num_points > 0) impl_->config.num_points = options.num_points;
  if (options.refine_iterations > 0) impl_->config.refine_iterations = options.refine_iterations;
  SetUpCpuThread(options.threads > 0 ? options.threads : NumThreads());
  impl_->device = PickDevice(options.device);
  impl_->net = TrackerNet(impl_->config);
  LoadModule(impl_->net, checkpoint, /*allow_missing_gate=*/options.chain);
  impl_->net->to(impl_->device);
  impl_->net->eval();
  impl_->backbone_key = BackboneKey(impl_->net, impl_->device);
}

Tracker::~Tracker() = default;

const TrackerConfig& Tracker::Config() const { return impl_->config; }

PointMatrix Tracker::SceneFlow(const SceneFlowPair& pair) {
  LT3D_CHECK_INPUT(pair.pc1.rows() > 0 && pair.pc2.rows() > 0, InvalidArgument, "scene flow {}: an empty point cloud",
                   pair.name);
  LT3D_CHECK_INPUT(pair.rgb1.rows() == pair.pc1.rows() && pair.rgb2.rows() == pair.pc2.rows(), InvalidArgument,
                   "scene flow {}: the tracker needs the colours of both clouds (rgb1, rgb2)", pair.name);
  SetUpCpuThread(impl_->options.threads);  // this call's thread may not be the constructor's
  torch::NoGradGuard no_grad;
  TrackerNet& net = impl_->net;
  const torch::Device device = impl_->device;
  auto encode = [&](const PointMatrix& xyz, const PointMatrix& rgb, uint64_t seed) {
    std::vector<int64_t> rows(xyz.rows());
    std::iota(rows.begin(), rows.end(), 0);
    KeepRandomSubset(rows, impl_->config.num_points, seed);
    PointMatrix x(rows.size(), 3), c(rows.size(), 3);
    for (size_t i = 0; i < rows.size(); ++i) {
      x.row(i) = xyz.row(rows[i]);
      c.row(i) = rgb.row(rows[i]);
    }
    return net->Encode(ToTensor(x).to(device), ToTensor(c).to(device));
  };
  FramePyramid f1 = encode(pair.pc1, pair.rgb1, synth::DeriveSeed(0, 0x7063));
  FramePyramid f2 = encode(pair.pc2, pair.rgb2, synth::DeriveSeed(1, 0x7063));
  const QueryState state = net->NewState(ToTensor(pair.pc1).to(device));
  const StepOutput out = net->Step(f1, f2, state, /*fusion=*/false, nullptr);
  const torch::Tensor flow = out.motion[0].to(torch::kCPU).contiguous();
  PointMatrix result(pair.pc1.rows(), 3);
  std::copy_n(flow.data_ptr<float>(), result.size(), result.data());
  return result;
}

Prediction Tracker::Track(const Sequence& sequence, TrackStats* stats, FrameCache* shared_cache) {
  LT3D_CHECK_INPUT(sequence.gt.has_value(), InvalidArgument, "track {}: the sequence has no queries (GT tracks)", sequence.name);
  std::unique_ptr<FrameCache> own_cache;
  if (!shared_cache) own_cache = std::make_unique<FrameCache>();
  FrameCache::Impl& cache = *(shared_cache ? shared_cache : own_cache.get())->impl_;
  if (cache.num_frames < 0) {
    cache.video = sequence.name;
    cache.num_frames = sequence.NumFrames();
  }
  LT3D_CHECK_INPUT(cache.video == sequence.name && cache.num_frames == sequence.NumFrames(), InvalidArgument,
                   "track {} ({} frames): the frame cache holds the video {} ({} frames); use one cache per video",
                   sequence.name, sequence.NumFrames(), cache.video, cache.num_frames);
  int frames_encoded = 0, frames_reused = 0;
  TrackStats cue_counts;
  FlowCue cue(sequence, impl_->options.flow_cue_options, &cache.flows);
  SetUpCpuThread(impl_->options.threads);  // this call's thread may not be the constructor's
  torch::NoGradGuard no_grad;
  const auto start = std::chrono::steady_clock::now();
  const TrackSet& gt = *sequence.gt;
  const int n = gt.num_tracks, num_frames = sequence.NumFrames();
  TrackerNet& net = impl_->net;
  const bool fusion = !impl_->options.chain;
  Prediction prediction;
  prediction.method = fusion ? "tracker3d" : "tracker3d_chain";
  prediction.tracks = TrackSet(n, num_frames);
  prediction.tracks.query_frame = gt.query_frame;
  prediction.tracks.query_xyz = gt.query_xyz;
  prediction.tracks.query_uv = gt.query_uv;
  std::fill(prediction.tracks.valid.begin(), prediction.tracks.valid.end(), 1);
  prediction.occlusion_score.assign(static_cast<size_t>(n) * num_frames, 0.f);
  std::vector<double> ratio_sum(impl_->config.NumLevels(), 0.0);
  int ratio_frames = 0, processed = 0;
  for (int i = 0; i < n; ++i) {
    const int t0 = std::clamp(gt.query_frame[i], 0, num_frames - 1);
    prediction.tracks.Xyz(i, t0) = Eigen::Map<const Eigen::Vector3f>(&gt.query_xyz[3 * i]);
  }
  // Flow-cue step 10. (tracker/flow_cue.h): each query's first appearance, read at its query frame.
  const bool gated = fusion && impl_->options.static_gate;
  const bool refind = gated && impl_->options.flow_cue && cue.Options().refind_min_ncc > 0;
  std::vector<float> appearance;
  if (refind) {
    appearance.assign(static_cast<size_t>(n) * cue.PatchSize(), 0.f);
    std::map<int, std::vector<int>> by_frame;
    for (int i = 0; i < n; ++i) by_frame[std::clamp(gt.query_frame[i], 0, num_frames - 1)].push_back(i);
    for (const auto& [t, tracks] : by_frame) {
      std::vector<float> xyz;
      for (int i : tracks) xyz.insert(xyz.end(), &gt.query_xyz[3 * i], &gt.query_xyz[3 * i] + 3);
      const std::vector<float> patches = cue.Appearances(t, xyz.data(), static_cast<int64_t>(tracks.size()));
      const size_t size = cue.PatchSize();
      for (size_t j = 0; j < tracks.size(); ++j) {
        std::copy_n(patches.data() + j * size, size, appearance.data() + static_cast<size_t>(tracks[j]) * size);
      }
    }
  }
  const int confirm_after = gated && impl_->options.flow_cue ? cue.Options().confirm_after_held : 0;
  std::unique_ptr<Progress> progress;
  if (impl_->options.progress && !IsQuiet()) progress = std::make_unique<Progress>("track " + sequence.name, 2L * num_frames);
  // direction +1: frames t0..end; -1: frames t0..0 (the time-reversed pass).
  for (int direction : {1, -1}) {
    MoveConfirmer confirm(n, confirm_after);
    std::vector<int> time_of(num_frames);  // step index -> frame
    for (int s = 0; s < num_frames; ++s) time_of[s] = direction > 0 ? s : num_frames - 1 - s;
    std::vector<int> start_step(n);
    int first_step = num_frames;
    for (int i = 0; i < n; ++i) {
      const int t0 = std::clamp(gt.query_frame[i], 0, num_frames - 1);
      start_step[i] = direction > 0 ? t0 : num_frames - 1 - t0;
      first_step = std::min(first_step, start_step[i]);
    }
    torch::Tensor query = ToTensor(PointMatrix(Eigen::Map<const PointMatrix>(gt.query_xyz.data(), n, 3))).to(impl_->device);
    QueryState state = net->NewState(query);
    // Frame t encoded, from the cache when it holds it (a copy: the tensors are shared, the
    // `touched` marks of this use are its own).
    auto load = [&](int step) {
      const int t = time_of[step];
      const std::pair<uint64_t, int> key{impl_->backbone_key, t};
      auto hit = cache.frames.find(key);
      if (hit != cache.frames.end()) {
        ++frames_reused;
        return hit->second;
      }
      const FrameCloud cloud = MakeFrameCloud(sequence.Frame(t), sequence.cameras[t], impl_->config.num_points, synth::DeriveSeed(t, 0x636c6f7564));
      FramePyramid pyramid = net->Encode(ToTensor(cloud.xyz).to(impl_->device), ToTensor(cloud.rgb).to(impl_->device));
      ++frames_encoded;
      const size_t bytes = PyramidBytes(pyramid);
      if (cache.bytes + bytes <= cache.max_bytes) {
        cache.frames.emplace(key, pyramid);
        cache.bytes += bytes;
      }
      return pyramid;
    };
    if (first_step >= num_frames - 1) continue;
    FramePyramid current = load(first_step);
    for (int s = first_step; s + 1 < num_frames; ++s) {
      FramePyramid next_frame = load(s + 1);
      ++processed;
      if (progress) progress->Tick();
      std::vector<int64_t> active;
      for (int i = 0; i < n; ++i) {
        if (start_step[i] <= s) active.push_back(i);
      }
      if (!active.empty()) {
        const torch::Tensor idx = torch::tensor(active, torch::kLong).to(impl_->device);
        QueryState sub{state.position.index_select(0, idx), state.motions.index_select(0, idx),
                       state.appearance0.index_select(0, idx), state.ring.index_select(0, idx),
                       state.age.index_select(0, idx)};
        QueryState moved;
        const StepOutput out = net->Step(current, next_frame, sub, fusion, &moved, gated);
        if (gated && impl_->options.flow_cue && out.moving.defined()) {
          ApplyFlowCue(cue, time_of[s], time_of[s + 1], sub.position, out.moving, &moved, &cue_counts, &confirm, &active);
        }
        if (refind) RefindQueries(cue, time_of[s + 1], gt, active, appearance, &moved, &cue_counts);
        if (confirm.After() > 0) {
          const torch::Tensor was = sub.position.to(torch::kCPU).contiguous();
          const torch::Tensor now = moved.position.to(torch::kCPU).contiguous();
          const float* b0 = was.data_ptr<float>();
          const float* b1 = now.data_ptr<float>();
          for (size_t a = 0; a < active.size(); ++a) {
            confirm.Moved(static_cast<int>(active[a]), !std::equal(b0 + 3 * a, b0 + 3 * a + 3, b1 + 3 * a));
          }
        }
        state.position.index_copy_(0, idx, moved.position);
        state.motions.index_copy_(0, idx, moved.motions);
        state.appearance0.index_copy_(0, idx, moved.appearance0);
        state.ring.index_copy_(0, idx, moved.ring);
        state.age.index_copy_(0, idx, moved.age);
        const torch::Tensor pos = moved.position.to(torch::kCPU).contiguous();
        const torch::Tensor occ = torch::sigmoid(out.occlusion[0]).to(torch::kCPU).contiguous();
        const float* p = pos.data_ptr<float>();
        const float* o = occ.data_ptr<float>();
        const int t = time_of[s + 1];
        for (size_t a = 0; a < active.size(); ++a) {
          prediction.tracks.Xyz(static_cast<int>(active[a]), t) = Eigen::Map<const Eigen::Vector3f>(p + 3 * a);
          prediction.occlusion_score[prediction.tracks.Index(static_cast<int>(active[a]), t)] = fusion ? o[a] : 0.f;
        }
        const std::vector<double> ratios = CompressionRatios(current);
        for (size_t l = 0; l < ratios.size(); ++l) ratio_sum[l] += ratios[l];
        ++ratio_frames;
      }
      current = std::move(next_frame);
    }
  }
  if (progress) progress->Finish();
  for (int i = 0; i < n; ++i) {
    for (int t = 0; t < num_frames; ++t) {
      const size_t k = prediction.tracks.Index(i, t);
      prediction.tracks.occluded[k] = prediction.occlusion_score[k] > 0.5f ? 1 : 0;
      const Eigen::Vector3d x_in_cam = sequence.cameras[t].cam_from_world * prediction.tracks.Xyz(i, t).cast<double>();
      const Eigen::Vector2d uv = sequence.cameras[t].intrinsics.Project(x_in_cam);
      prediction.tracks.Uv(i, t) = uv.cast<float>();
    }
  }
  if (!fusion) prediction.occlusion_score.clear();
  if (stats) {
    stats->frames = processed;
    stats->frames_encoded = frames_encoded;
    stats->frames_reused = frames_reused;
    stats->steps_moving = cue_counts.steps_moving;
    stats->steps_flow_cue = cue_counts.steps_flow_cue;
    stats->steps_cue_neighbours = cue_counts.steps_cue_neighbours;
    stats->steps_cue_still = cue_counts.steps_cue_still;
    stats->steps_cue_held = cue_counts.steps_cue_held;
    stats->steps_refound = cue_counts.steps_refound;
    stats->steps_move_deferred = cue_counts.steps_move_deferred;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats->compression_ratio.assign(ratio_sum.size(), 0.0);
    for (size_t l = 0; l < ratio_sum.size(); ++l) stats->compression_ratio[l] = ratio_frames ? ratio_sum[l] / ratio_frames : 0.0;
  }
  return prediction;
}

}  // namespace lt3d::tracker
