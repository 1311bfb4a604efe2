#include "lifting/lift.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "core/error.h"
#include "core/huge_pages.h"
#include "core/parallel.h"
#include "lifting/lift_kernels.h"

namespace lt3d {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// Tracks per parallel task: large enough to amortise scheduling, small enough to balance.
constexpr int kTracksPerBlock = 512;
// Blocks per thread between two growths of the result's arrays: their fill and values of that
// many blocks (T=8: 110 KB a block) stay in the caches between being zeroed and written.
constexpr int kBlocksPerThreadStep = 4;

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
  const size_t N = static_cast<size_t>(num_tracks);
  const bool edge_aware = options.sampling.interp == Interp::kEdgeAware;
  const std::ptrdiff_t num_blocks = (num_tracks + kTracksPerBlock - 1) / kTracksPerBlock;
  auto block_range = [&](std::ptrdiff_t b) {
    const int i0 = static_cast<int>(b) * kTracksPerBlock;
    return std::make_pair(i0, std::min(num_tracks, i0 + kTracksPerBlock));
  };

  // A frame-major copy of the 2D source's pixels (a blocked transpose: each block of tracks is
  // read once), so that each frame's sampling reads and writes contiguous rows instead of one
  // element per track row. Only visible points are sampled (an occluded pixel shows the
  // occluder's depth): an occluded point's u is NaN here, which every sampling mode answers
  // with no depth, so that each block samples its row in place without packing. The
  // frame-major arrays are scratch whose every element is written before it is read, so they
  // are not zeroed, and they live on huge pages (core/huge_pages.h): their page faults cost
  // more than the sampling.
  const size_t num_points = N * num_frames;
  const std::unique_ptr<float[]> uv_ft = UninitialisedOnHugePages<float>(2 * num_points);
  ParallelFor(0, num_blocks, [&](std::ptrdiff_t b) {
    const auto [i0, i1] = block_range(b);
    for (int i = i0; i < i1; ++i) {
      const size_t row = tracks_2d.Index(i, 0);
      for (int t = 0; t < num_frames; ++t) {
        const size_t ft = static_cast<size_t>(t) * N + i;
        uv_ft[2 * ft] = tracks_2d.occluded[row + t] ? kNaN : tracks_2d.uv[2 * (row + t)];
        uv_ft[2 * ft + 1] = tracks_2d.uv[2 * (row + t) + 1];
      }
    }
  });
  // Per frame: the depth of every point, NaN where it was not sampled (occluded, or no valid
  // depth at its pixel: SampleDepths gives NaN exactly where it finds none).
  const std::unique_ptr<float[]> z_ft = UninitialisedOnHugePages<float>(num_points);
  // Edge-aware memory: the world point of the track's last sampled frame, re-expressed in each
  // new camera so that camera motion does not read as a depth change.
  std::vector<Eigen::Vector3d> last_x_in_world(edge_aware ? N : 0);
  std::vector<uint8_t> has_last(edge_aware ? N : 0, 0);
  std::vector<int> discontinuities(edge_aware ? N : 0, 0);

  const int in_flight = options.frames_in_flight > 0 ? options.frames_in_flight : NumThreads();
  std::vector<cv::Mat> depth_window(in_flight);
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
      const Rigid3 world_from_cam = edge_aware ? cam.WorldFromCam() : Rigid3();
      const float* uv_row = &uv_ft[2 * N * t];
      float* z_row = &z_ft[N * t];
      ParallelFor(0, num_blocks, [&](std::ptrdiff_t b) {
        const auto [i0, i1] = block_range(b);
        const size_t count = i1 - i0;
        uint8_t has[kTracksPerBlock];
        if (!edge_aware) {
          SampleDepths(
              view, &uv_row[2 * i0], count, options.sampling, nullptr, &z_row[i0], has, nullptr);
          return;
        }
        float previous_z[kTracksPerBlock] = {};
        uint8_t edge[kTracksPerBlock];
        for (size_t j = 0; j < count; ++j) {
          const size_t i = i0 + j;
          previous_z[j] = has_last[i]
                              ? static_cast<float>((cam.cam_from_world * last_x_in_world[i]).z())
                              : kNaN;
        }
        SampleDepths(
            view, &uv_row[2 * i0], count, options.sampling, previous_z, &z_row[i0], has, edge);
        for (size_t j = 0; j < count; ++j) {
          if (!has[j]) continue;
          const size_t i = i0 + j;
          last_x_in_world[i] =
              world_from_cam *
              cam.intrinsics.Unproject(uv_row[2 * i], uv_row[2 * i + 1], z_row[i]);
          has_last[i] = 1;
          discontinuities[i] += edge[j];
        }
      });
    }
  }

  // Back to track-major, block by block: the temporal fill, back-projection with each frame's
  // K and world_from_cam (lifting/lift_kernels.h), the depth origins and the counts (integers
  // per block, added in block order). The result's arrays are reserved on huge pages and grown
  // a few blocks at a time just before those blocks are written, so that their zero fill and
  // their values meet in the cache instead of each crossing memory; the 2D source's arrays are
  // appended as copies, without a fill.
  LiftResult result;
  TrackSet& out = result.tracks;
  out.num_tracks = num_tracks;
  out.num_frames = num_frames;
  ReserveOnHugePages(out.uv, tracks_2d.uv.size());
  ReserveOnHugePages(out.occluded, num_points);
  ReserveOnHugePages(out.valid, num_points);
  ReserveOnHugePages(out.xyz, 3 * num_points);
  ReserveOnHugePages(result.z_in_cam, num_points);
  ReserveOnHugePages(result.origin, num_points);
  out.query_frame = tracks_2d.query_frame;
  out.query_uv = tracks_2d.query_uv;
  out.query_xyz.resize(3 * N);
  const LiftCameras cameras(seq.cameras);
  struct BlockCounts {
    long visible = 0, sampled = 0, interpolated = 0, held = 0, none = 0;
  };
  std::vector<BlockCounts> block_counts(num_blocks);
  const std::ptrdiff_t blocks_per_step = kBlocksPerThreadStep * NumThreads();
  for (std::ptrdiff_t b0 = 0; b0 < num_blocks; b0 += blocks_per_step) {
    const std::ptrdiff_t b1 = std::min(num_blocks, b0 + blocks_per_step);
    const size_t p0 = tracks_2d.Index(block_range(b0).first, 0);
    const size_t p1 = tracks_2d.Index(block_range(b1 - 1).second, 0);
    const float* uv_2d = tracks_2d.uv.data();
    const uint8_t *occluded_2d = tracks_2d.occluded.data(), *valid_2d = tracks_2d.valid.data();
    out.uv.insert(out.uv.end(), uv_2d + 2 * p0, uv_2d + 2 * p1);
    out.occluded.insert(out.occluded.end(), occluded_2d + p0, occluded_2d + p1);
    out.valid.insert(out.valid.end(), valid_2d + p0, valid_2d + p1);
    out.xyz.resize(3 * p1);
    result.z_in_cam.resize(p1);
    result.origin.resize(p1);
    ParallelFor(b0, b1, [&](std::ptrdiff_t b) {
      const auto [i0, i1] = block_range(b);
      BlockCounts& c = block_counts[b];
      const size_t q0 = tracks_2d.Index(i0, 0), q1 = tracks_2d.Index(i1, 0);
      c.visible = std::count(
          tracks_2d.occluded.data() + q0, tracks_2d.occluded.data() + q1, uint8_t{0});
      // The block's depths, frame-major rows to track-major (a tile that stays in L1/L2),
      // counting each track's frames without depth.
      const int count = i1 - i0;
      float* z_block = result.z_in_cam.data() + q0;
      int missing[kTracksPerBlock] = {};
      for (int t = 0; t < num_frames; ++t) {
        const float* z_row = &z_ft[static_cast<size_t>(t) * N + i0];
        for (int j = 0; j < count; ++j) {
          z_block[static_cast<size_t>(j) * num_frames + t] = z_row[j];
          missing[j] += std::isnan(z_row[j]);
        }
      }
      DepthOrigin* origin_block = result.origin.data() + q0;
      std::fill(origin_block, origin_block + (q1 - q0), DepthOrigin::kSampled);
      std::vector<uint8_t> sampled;
      c.sampled = static_cast<long>(q1 - q0);
      for (int j = 0; j < count; ++j) {
        if (missing[j] == 0) continue;
        c.sampled -= missing[j];
        float* z = z_block + static_cast<size_t>(j) * num_frames;
        sampled.resize(num_frames);
        for (int t = 0; t < num_frames; ++t) sampled[t] = !std::isnan(z[t]);
        InterpolateDepthOverTime(
            num_frames, sampled.data(), z, origin_block + static_cast<size_t>(j) * num_frames);
      }
      BackProjectRun(cameras,
                     0,
                     tracks_2d.uv.data() + 2 * q0,
                     result.z_in_cam.data() + q0,
                     q1 - q0,
                     out.xyz.data() + 3 * q0,
                     result.origin.data() + q0);
      for (size_t p = q0; p < q1; ++p) {
        const DepthOrigin origin = result.origin[p];
        c.interpolated += origin == DepthOrigin::kInterpolated;
        c.held += origin == DepthOrigin::kHeld;
        c.none += origin == DepthOrigin::kNone;
      }
      for (int i = i0; i < i1; ++i) {
        const int q = tracks_2d.query_frame[i];
        const bool has_query = q >= 0 && q < num_frames;
        for (int k = 0; k < 3; ++k) {
          out.query_xyz[3 * i + k] = has_query ? out.xyz[3 * (tracks_2d.Index(i, q)) + k] : kNaN;
        }
      }
    });
  }
  LiftStats& stats = result.stats;
  stats.num_points = static_cast<long>(num_points);
  for (const BlockCounts& c : block_counts) {
    stats.num_visible += c.visible;
    stats.num_sampled += c.sampled;
    stats.num_interpolated += c.interpolated;
    stats.num_held += c.held;
    stats.num_no_depth += c.none;
  }
  for (int count : discontinuities) stats.num_at_discontinuity += count;
  stats.num_visible_no_depth = stats.num_visible - stats.num_sampled;
  return result;
}

}  // namespace lt3d
