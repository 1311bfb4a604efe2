#include "lifting/lift.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "core/parallel.h"
#include "lifting/projection.h"

namespace lt3d {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// Tracks per parallel task: large enough to amortise scheduling, small enough to balance.
constexpr int kTracksPerBlock = 512;

}  // namespace

std::string LiftOptions::Validate() const {
  const std::string why = sampling.Validate();
  if (!why.empty()) return "sampling: " + why;
  if (frames_in_flight < 0) {
    return fmt::format("frames_in_flight must be >= 0 (got {})", frames_in_flight);
  }
  return "";
}

std::string LiftStats::Summary() const {
  std::string line = fmt::format(
      "lifted {} points (visible {}: sampled {}, no depth {}); interpolated {}, held {}, "
      "without depth {}",
      num_points,
      num_visible,
      num_sampled,
      num_visible_no_depth,
      num_interpolated,
      num_held,
      num_no_depth);
  if (num_at_discontinuity > 0) {
    line += fmt::format("; {} at depth discontinuities", num_at_discontinuity);
  }
  return line;
}

Prediction LiftResult::AsPrediction(const std::string& method) const {
  Prediction prediction;
  prediction.tracks = tracks;
  prediction.method = method;
  return prediction;
}

void InterpolateDepthOverTime(int num_frames,
                              const uint8_t* sampled,
                              float* z,
                              DepthOrigin* origin) {
  int prev = -1;  // last sampled frame before t
  for (int t = 0; t < num_frames; ++t) {
    if (sampled[t]) {
      origin[t] = DepthOrigin::kSampled;
      prev = t;
      continue;
    }
    int next = t + 1;
    while (next < num_frames && !sampled[next]) ++next;
    const bool has_next = next < num_frames;
    for (int s = t; s < next; ++s) {
      if (prev >= 0 && has_next) {
        const float a = static_cast<float>(s - prev) / static_cast<float>(next - prev);
        z[s] = z[prev] + a * (z[next] - z[prev]);
        origin[s] = DepthOrigin::kInterpolated;
      } else if (prev >= 0 || has_next) {
        z[s] = z[prev >= 0 ? prev : next];
        origin[s] = DepthOrigin::kHeld;
      } else {
        z[s] = kNaN;
        origin[s] = DepthOrigin::kNone;
      }
    }
    t = next - 1;
  }
}

LiftResult LiftTracks(const Sequence& seq, const TrackSet& tracks_2d, const LiftOptions& options) {
  const std::string bad_options = options.Validate();
  LT3D_CHECK_INPUT(bad_options.empty(), InvalidArgument, "lift options: {}", bad_options);
  const std::string bad_tracks = tracks_2d.Validate();
  LT3D_CHECK_INPUT(bad_tracks.empty(), InvalidArgument, "2D tracks: {}", bad_tracks);
  LT3D_CHECK_INPUT(seq.frames != nullptr, InvalidArgument, "sequence '{}' has no frames", seq.name);
  LT3D_CHECK_INPUT(tracks_2d.num_frames == seq.NumFrames(),
                   InvalidArgument,
                   "2D tracks have {} frames, sequence '{}' has {}",
                   tracks_2d.num_frames,
                   seq.name,
                   seq.NumFrames());
  LT3D_CHECK_INPUT(seq.frames->NumFrames() == seq.NumFrames(),
                   InvalidArgument,
                   "sequence '{}': {} frames but {} cameras",
                   seq.name,
                   seq.frames->NumFrames(),
                   seq.NumFrames());
  const int num_tracks = tracks_2d.num_tracks, num_frames = tracks_2d.num_frames;
  const size_t num_points = static_cast<size_t>(num_tracks) * num_frames;
  const bool edge_aware = options.sampling.interp == Interp::kEdgeAware;

  // Frame-major scratch so each frame's sampling reads and writes contiguous arrays.
  std::vector<float> uv_t(2 * static_cast<size_t>(num_tracks));
  std::vector<float> z_t(num_tracks), previous_z_t(num_tracks);
  std::vector<uint8_t> has_t(num_tracks), edge_t(num_tracks);
  // Edge-aware memory: the world point of the track's last sampled frame, re-expressed in each
  // new camera so that camera motion does not read as a depth change.
  std::vector<Eigen::Vector3d> last_x_in_world(edge_aware ? num_tracks : 0);
  std::vector<uint8_t> has_last(edge_aware ? num_tracks : 0, 0);
  std::vector<int> discontinuities(edge_aware ? num_tracks : 0, 0);

  std::vector<float> z_in_cam(num_points, kNaN);
  std::vector<uint8_t> sampled(num_points, 0);
  LiftStats stats;
  stats.num_points = static_cast<long>(num_points);

  const int in_flight = options.frames_in_flight > 0 ? options.frames_in_flight : NumThreads();
  std::vector<cv::Mat> depth_window(in_flight);
  const std::ptrdiff_t num_blocks = (num_tracks + kTracksPerBlock - 1) / kTracksPerBlock;
  for (int t0 = 0; t0 < num_frames; t0 += in_flight) {
    const int t1 = std::min(num_frames, t0 + in_flight);
    ParallelFor(t0, t1, [&](std::ptrdiff_t t) { depth_window[t - t0] = seq.Frame(t).depth; });
    for (int t = t0; t < t1; ++t) {
      cv::Mat depth = std::move(depth_window[t - t0]);
      LT3D_CHECK_INPUT(!depth.empty() && depth.type() == CV_32FC1,
                       InvalidArgument,
                       "sequence '{}' frame {}: depth map missing or not CV_32FC1",
                       seq.name,
                       t);
      const Camera& cam = seq.cameras[t];
      // K must describe the depth map's pixels, or back-projection would silently be wrong.
      LT3D_CHECK_INPUT(depth.cols == cam.intrinsics.width && depth.rows == cam.intrinsics.height,
                       InvalidArgument,
                       "sequence '{}' frame {}: depth map is {}x{} but the camera is {}x{}",
                       seq.name,
                       t,
                       depth.cols,
                       depth.rows,
                       cam.intrinsics.width,
                       cam.intrinsics.height);
      const DepthView view = DepthView::FromMat(depth);
      const Rigid3 world_from_cam = cam.WorldFromCam();
      ParallelFor(0, num_blocks, [&](std::ptrdiff_t b) {
        const int i0 = static_cast<int>(b) * kTracksPerBlock;
        const int i1 = std::min(num_tracks, i0 + kTracksPerBlock);
        // Only visible points are sampled (an occluded pixel shows the occluder's depth): they
        // are packed into slots i0, i0 + 1, ... of the frame scratch, ids[k] naming slot k's track.
        std::vector<int> ids;
        ids.reserve(i1 - i0);
        for (int i = i0; i < i1; ++i) {
          if (tracks_2d.Occluded(i, t)) continue;
          const size_t p = tracks_2d.Index(i, t);
          const size_t slot = i0 + ids.size();
          uv_t[2 * slot] = tracks_2d.uv[2 * p];
          uv_t[2 * slot + 1] = tracks_2d.uv[2 * p + 1];
          previous_z_t[slot] =
              edge_aware && has_last[i]
                  ? static_cast<float>((cam.cam_from_world * last_x_in_world[i]).z())
                  : kNaN;
          ids.push_back(i);
        }
        SampleDepths(view,
                     &uv_t[2 * i0],
                     ids.size(),
                     options.sampling,
                     &previous_z_t[i0],
                     &z_t[i0],
                     &has_t[i0],
                     &edge_t[i0]);
        for (size_t k = 0; k < ids.size(); ++k) {
          const size_t slot = i0 + k;
          if (!has_t[slot]) continue;
          const int i = ids[k];
          const size_t p = tracks_2d.Index(i, t);
          z_in_cam[p] = z_t[slot];
          sampled[p] = 1;
          if (edge_aware) {
            last_x_in_world[i] =
                world_from_cam *
                cam.intrinsics.Unproject(uv_t[2 * slot], uv_t[2 * slot + 1], z_t[slot]);
            has_last[i] = 1;
            discontinuities[i] += edge_t[slot];
          }
        }
      });
    }
  }
  // Counted serially from per-point and per-track arrays: no order-dependent reduction.
  for (size_t p = 0; p < num_points; ++p) {
    stats.num_visible += tracks_2d.occluded[p] == 0;
    stats.num_sampled += sampled[p];
  }
  for (int count : discontinuities) stats.num_at_discontinuity += count;
  stats.num_visible_no_depth = stats.num_visible - stats.num_sampled;

  std::vector<DepthOrigin> origin(num_points, DepthOrigin::kNone);
  ParallelFor(0, num_tracks, [&](std::ptrdiff_t i) {
    const size_t p0 = tracks_2d.Index(static_cast<int>(i), 0);
    InterpolateDepthOverTime(num_frames, &sampled[p0], &z_in_cam[p0], &origin[p0]);
  });

  LiftResult result;
  result.tracks = tracks_2d;
  result.tracks.xyz = BackProjectTracks(tracks_2d, z_in_cam, seq.cameras);
  for (size_t p = 0; p < num_points; ++p) {
    // A point whose pixel is not finite cannot be back-projected whatever its depth.
    if (std::isnan(result.tracks.xyz[3 * p])) origin[p] = DepthOrigin::kNone;
    switch (origin[p]) {
      case DepthOrigin::kSampled:
        break;
      case DepthOrigin::kInterpolated:
        ++stats.num_interpolated;
        break;
      case DepthOrigin::kHeld:
        ++stats.num_held;
        break;
      case DepthOrigin::kNone:
        ++stats.num_no_depth;
        break;
    }
  }
  for (int i = 0; i < num_tracks; ++i) {
    const int q = tracks_2d.query_frame[i];
    const bool has_query = q >= 0 && q < num_frames;
    for (int c = 0; c < 3; ++c) {
      result.tracks.query_xyz[3 * i + c] =
          has_query ? result.tracks.xyz[3 * tracks_2d.Index(i, q) + c] : kNaN;
    }
  }
  result.z_in_cam = std::move(z_in_cam);
  result.origin = std::move(origin);
  result.stats = stats;
  return result;
}

}  // namespace lt3d
