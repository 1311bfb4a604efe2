#include "synth/synth.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "core/error.h"
#include "core/parallel.h"
#include "synth/random.h"

namespace lt3d::synth {

namespace {

constexpr uint64_t kTrackSalt = 0x545241434bULL;  // "TRACK"
constexpr uint64_t kFlowSalt = 0x464c4f57ULL;     // "FLOW"
// Pixels drawn per track before giving up the preference for an object, and in all.
constexpr int kObjectTries = 100;
constexpr int kMaxTries = 10000;

// A surface point visible at frame t, drawn at a random pixel of that frame.
SurfacePoint SampleVisiblePoint(const SynthScene& scene, int t, bool want_object, Rng& rng) {
  const SynthOptions& options = scene.Options();
  for (int attempt = 0; attempt < kMaxTries; ++attempt) {
    const int u = rng.UniformInt(0, options.width - 1);
    const int v = rng.UniformInt(0, options.height - 1);
    const SurfaceHit hit = scene.CastPixel(t, u, v);
    if (!hit.hit) continue;
    if (want_object && attempt < kObjectTries && hit.point.instance == 0) continue;
    // The pixel's own surface point is visible unless float rounding moves its projection onto
    // a neighbouring pixel across a silhouette; such rare points are redrawn.
    if (scene.Observe(hit.point, t).occluded) continue;
    return hit.point;
  }
  LT3D_ASSERT_MSG(false, "no visible surface found in frame {} after {} pixels", t, kMaxTries);
  return {};
}

// `count` distinct entries of `items` drawn at random (all when there are fewer), in the items'
// order.
std::vector<int> RandomSubset(const std::vector<int>& items, int count, uint64_t seed) {
  if (count <= 0 || static_cast<size_t>(count) >= items.size()) return items;
  std::vector<int> pool = items;
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    const int j = rng.UniformInt(i, static_cast<int>(pool.size()) - 1);
    std::swap(pool[i], pool[j]);
  }
  pool.resize(count);
  std::sort(pool.begin(), pool.end());
  return pool;
}

using Cloud = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Back-projects the given pixels (row-major indices) of a rendered frame into its camera frame.
void BackProject(const FrameData& frame,
                 const Intrinsics& intrinsics,
                 const std::vector<int>& pixels,
                 Cloud* points,
                 Cloud* colours) {
  const int w = frame.depth.cols;
  points->resize(static_cast<Eigen::Index>(pixels.size()), 3);
  colours->resize(static_cast<Eigen::Index>(pixels.size()), 3);
  for (size_t i = 0; i < pixels.size(); ++i) {
    const int u = pixels[i] % w, v = pixels[i] / w;
    const double z = frame.depth.at<float>(v, u);
    points->row(i) = intrinsics.Unproject(u, v, z).cast<float>().transpose();
    const cv::Vec3b rgb = frame.rgb.at<cv::Vec3b>(v, u);
    colours->row(i) = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]).transpose() / 255.0f;
  }
}

std::vector<int> PixelsWithSurface(const std::vector<SurfacePoint>& surface) {
  std::vector<int> pixels;
  pixels.reserve(surface.size());
  for (size_t i = 0; i < surface.size(); ++i) {
    if (surface[i].instance >= 0) pixels.push_back(static_cast<int>(i));
  }
  return pixels;
}

}  // namespace

TrackSet GenerateTracks(const SynthScene& scene, std::vector<SurfacePoint>* points) {
  const SynthOptions& options = scene.Options();
  const int num_tracks = options.num_tracks, num_frames = scene.NumFrames();
  TrackSet tracks(num_tracks, num_frames);
  if (points != nullptr) points->assign(num_tracks, SurfacePoint{});
  ParallelFor(0, num_tracks, [&](std::ptrdiff_t index) {
    const int i = static_cast<int>(index);
    Rng rng(DeriveSeed(options.seed, kTrackSalt, i));
    const int query_frame =
        options.query_mode == QueryMode::kStrided ? rng.UniformInt(0, num_frames - 1) : 0;
    const bool want_object = rng.Uniform() < options.object_track_fraction;
    const SurfacePoint point = SampleVisiblePoint(scene, query_frame, want_object, rng);
    if (points != nullptr) (*points)[i] = point;
    for (int t = 0; t < num_frames; ++t) {
      const PointObservation obs = scene.Observe(point, t);
      tracks.Xyz(i, t) = obs.x_in_world.cast<float>();
      tracks.Uv(i, t) = obs.uv.cast<float>();
      tracks.occluded[tracks.Index(i, t)] = obs.occluded ? 1 : 0;
      tracks.valid[tracks.Index(i, t)] = obs.valid ? 1 : 0;
    }
    tracks.query_frame[i] = query_frame;
    for (int c = 0; c < 3; ++c) tracks.query_xyz[3 * i + c] = tracks.Xyz(i, query_frame)[c];
    for (int c = 0; c < 2; ++c) tracks.query_uv[2 * i + c] = tracks.Uv(i, query_frame)[c];
  });
  return tracks;
}

Sequence GenerateSequence(const SynthOptions& options) {
  auto scene = std::make_shared<const SynthScene>(options);
  Sequence sequence;
  sequence.name = options.SequenceName();
  sequence.source_format = "synth";
  sequence.width = options.width;
  sequence.height = options.height;
  sequence.cameras = scene->Cameras();
  sequence.frames = std::make_shared<LambdaFrames>(scene->NumFrames(),
                                                   [scene](int t) { return scene->Render(t); });
  sequence.gt = GenerateTracks(*scene);
  sequence.query_mode = options.query_mode;
  return sequence;
}

std::vector<SceneFlowPair> GenerateSceneFlowPairs(const SynthOptions& options) {
  LT3D_CHECK_INPUT(options.num_frames >= 2,
                   InvalidArgument,
                   "scene flow needs at least 2 frames (num_frames = {})",
                   options.num_frames);
  const SynthScene scene(options);
  std::vector<SceneFlowPair> pairs;
  std::vector<SurfacePoint> surface_next;
  FrameData frame_next = scene.Render(0, &surface_next);
  for (int t = 0; t + 1 < scene.NumFrames(); ++t) {
    const FrameData frame = frame_next;
    const std::vector<SurfacePoint> surface = std::move(surface_next);
    frame_next = scene.Render(t + 1, &surface_next);
    const Camera& camera = scene.Cameras()[t];

    // Where each pixel's surface point is at t + 1 and whether it is visible there.
    std::vector<Eigen::Vector3d> next_in_cam(surface.size());
    std::vector<uint8_t> visible_next(surface.size(), 0);
    ParallelFor(0, static_cast<std::ptrdiff_t>(surface.size()), [&](std::ptrdiff_t p) {
      if (surface[p].instance < 0) return;
      const PointObservation obs = scene.Observe(surface[p], t + 1);
      next_in_cam[p] = obs.x_in_cam;
      visible_next[p] = obs.occluded ? 0 : 1;
    });

    std::vector<int> candidates = PixelsWithSurface(surface);
    if (options.flow_drop_occluded) {
      candidates.erase(
          std::remove_if(
              candidates.begin(), candidates.end(), [&](int p) { return visible_next[p] == 0; }),
          candidates.end());
    }
    const std::vector<int> pixels1 =
        RandomSubset(candidates, options.flow_points, DeriveSeed(options.seed, kFlowSalt, 2 * t));
    const std::vector<int> pixels2 = RandomSubset(PixelsWithSurface(surface_next),
                                                  options.flow_points,
                                                  DeriveSeed(options.seed, kFlowSalt, 2 * t + 1));

    SceneFlowPair pair;
    pair.name = fmt::format("{}/{:04d}", options.SequenceName(), t);
    pair.intrinsics = camera.intrinsics;
    BackProject(frame, camera.intrinsics, pixels1, &pair.pc1, &pair.rgb1);
    BackProject(frame_next, scene.Cameras()[t + 1].intrinsics, pixels2, &pair.pc2, &pair.rgb2);
    pair.flow.resize(pair.pc1.rows(), 3);
    pair.valid.resize(pixels1.size());
    for (size_t i = 0; i < pixels1.size(); ++i) {
      const int p = pixels1[i];
      pair.flow.row(i) = next_in_cam[p].cast<float>().transpose() - pair.pc1.row(i);
      pair.valid[i] = visible_next[p];
    }
    pairs.push_back(std::move(pair));
  }
  return pairs;
}

}  // namespace lt3d::synth
