// Depth-sampling throughput on 960x540 depth maps at random sub-pixel positions, single core:
// the lifting kernels (lifting/depth_sampling.h; bilinear on its run-time-chosen AVX2 path, and
// on its scalar path) next to a naive per-point reference written the
// way a direct port of the numpy gather reads (cv::Mat::at, std::floor, a corner list), which
// also checks that both agree, and LiftTracks end to end (sampling, temporal fill and
// back-projection). Exits 1 if the fast and naive kernels disagree.
// Usage: lt3d_bench_lifting [num_points]
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "core/parallel.h"
#include "lifting/depth_sampling.h"
#include "lifting/lift.h"

namespace {

using lt3d::DepthSampleOptions;
using lt3d::Interp;

constexpr int kWidth = 960, kHeight = 540;
constexpr int kRepeats = 7;

// A scene of slanted planes with depth steps and 2% invalid pixels (0, NaN, inf).
cv::Mat MakeDepth(std::mt19937& rng) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float invalid[] = {
      0.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()};
  cv::Mat depth(kHeight, kWidth, CV_32FC1);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      float z = 1.0f + 0.004f * y + static_cast<float>((x / 80 + y / 60) % 4) * 1.5f;
      if (unit(rng) < 0.02f) z = invalid[static_cast<int>(unit(rng) * 2.999f)];
      depth.at<float>(y, x) = z;
    }
  }
  return depth;
}

// The reference: renormalised bilinear over valid corners of positive weight, in double.
float NaiveBilinear(const cv::Mat& depth, float u, float v, float max_depth_m) {
  if (!(u >= -0.5f && v >= -0.5f && u < depth.cols - 0.5f && v < depth.rows - 0.5f)) {
    return std::numeric_limits<float>::quiet_NaN();
  }
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const double ax = u - x0, ay = v - y0;
  struct Corner {
    int x, y;
    double w;
  };
  const std::vector<Corner> corners = {{x0, y0, (1 - ax) * (1 - ay)},
                                       {x0 + 1, y0, ax * (1 - ay)},
                                       {x0, y0 + 1, (1 - ax) * ay},
                                       {x0 + 1, y0 + 1, ax * ay}};
  double num = 0, den = 0;
  for (const Corner& c : corners) {
    if (c.x < 0 || c.y < 0 || c.x >= depth.cols || c.y >= depth.rows || c.w <= 0) continue;
    const float z = depth.at<float>(c.y, c.x);
    if (!std::isfinite(z) || z <= 0 || z > max_depth_m) continue;
    num += c.w * z;
    den += c.w;
  }
  return den > 0 ? static_cast<float>(num / den) : std::numeric_limits<float>::quiet_NaN();
}

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Per-core cost is this thread's CPU time, not wall time, so that time spent descheduled on a
// busy machine does not count; the best of several runs drops cache and frequency noise.
template <typename Fn>
double BestCpuSeconds(Fn&& fn) {
  double best = 1e30;
  for (int r = 0; r < kRepeats; ++r) {
    const double start = ThreadCpuSeconds();
    fn();
    best = std::min(best, ThreadCpuSeconds() - start);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const size_t n = argc > 1 ? static_cast<size_t>(std::atol(argv[1])) : 4000000;
  lt3d::SetNumThreads(1);
  std::mt19937 rng(2024);
  const cv::Mat depth = MakeDepth(rng);
  const lt3d::DepthView view = lt3d::DepthView::FromMat(depth);
  std::vector<float> uv(2 * n), previous_z(n);
  std::uniform_real_distribution<float> ud(0.0f, kWidth - 1.0f), vd(0.0f, kHeight - 1.0f);
  std::uniform_real_distribution<float> zd(1.0f, 7.0f);
  for (size_t k = 0; k < n; ++k) {
    uv[2 * k] = ud(rng);
    uv[2 * k + 1] = vd(rng);
    previous_z[k] = zd(rng);
  }
  std::vector<float> z(n), z_naive(n);
  std::vector<uint8_t> has(n), edge(n);

  std::printf("depth sampling, %dx%d map, %zu random sub-pixel positions, 1 thread, best of %d\n",
              kWidth,
              kHeight,
              n,
              kRepeats);
  std::printf("%-28s %10s %12s\n", "kernel", "cpu s", "M points/s");
  auto report = [&](const char* name, double seconds) {
    std::printf("%-28s %10.4f %12.1f\n", name, seconds, n / seconds / 1e6);
  };
  for (Interp interp : {Interp::kBilinear, Interp::kNearest, Interp::kEdgeAware}) {
    DepthSampleOptions options;
    options.interp = interp;
    const double seconds = BestCpuSeconds([&] {
      lt3d::SampleDepths(
          view, uv.data(), n, options, previous_z.data(), z.data(), has.data(), edge.data());
    });
    report(("lt3d " + lt3d::InterpName(interp)).c_str(), seconds);
  }
  DepthSampleOptions bilinear;
  // The bilinear kernel's scalar path (the one CPUs without AVX2 run).
  const double scalar_seconds = BestCpuSeconds([&] {
    lt3d::SampleBilinear(
        view, uv.data(), n, bilinear.max_depth_m, z.data(), lt3d::KernelPath::kScalar);
  });
  report("lt3d bilinear, scalar path", scalar_seconds);
  lt3d::SampleDepths(view, uv.data(), n, bilinear, nullptr, z.data(), has.data(), nullptr);
  const double naive_seconds = BestCpuSeconds([&] {
    for (size_t k = 0; k < n; ++k) {
      z_naive[k] = NaiveBilinear(depth, uv[2 * k], uv[2 * k + 1], bilinear.max_depth_m);
    }
  });
  report("naive bilinear (reference)", naive_seconds);

  // End to end through LiftTracks: sampling, temporal fill and back-projection to the world
  // frame, over an in-memory sequence of the same map (frame loading excluded).
  const int num_frames = 8;
  const int num_tracks = static_cast<int>(n / num_frames);
  lt3d::Sequence seq;
  seq.name = "bench";
  seq.width = kWidth;
  seq.height = kHeight;
  lt3d::Camera cam;
  cam.intrinsics.fx = cam.intrinsics.fy = 576;
  cam.intrinsics.cx = 479.5;
  cam.intrinsics.cy = 269.5;
  cam.intrinsics.width = kWidth;
  cam.intrinsics.height = kHeight;
  seq.cameras.assign(num_frames, cam);
  std::vector<lt3d::FrameData> frames(num_frames);
  for (lt3d::FrameData& frame : frames) frame.depth = depth;
  seq.frames = std::make_shared<lt3d::InMemoryFrames>(std::move(frames));
  lt3d::TrackSet tracks_2d(num_tracks, num_frames);
  std::copy(uv.begin(), uv.begin() + tracks_2d.uv.size(), tracks_2d.uv.begin());
  lt3d::LiftOptions lift_options;
  lt3d::LiftResult lifted;
  const double lift_seconds =
      BestCpuSeconds([&] { lifted = lt3d::LiftTracks(seq, tracks_2d, lift_options); });
  report("LiftTracks bilinear", lift_seconds);
  // FNV-1a over the bytes of the lifted points, depths and origins, so that two builds can be
  // compared for bit-identical lifting.
  uint64_t hash = 1469598103934665603ull;
  auto add_bytes = [&](const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t k = 0; k < size; ++k) {
      hash ^= bytes[k];
      hash *= 1099511628211ull;
    }
  };
  add_bytes(lifted.tracks.xyz.data(), lifted.tracks.xyz.size() * sizeof(float));
  add_bytes(lifted.tracks.query_xyz.data(), lifted.tracks.query_xyz.size() * sizeof(float));
  add_bytes(lifted.z_in_cam.data(), lifted.z_in_cam.size() * sizeof(float));
  add_bytes(lifted.origin.data(), lifted.origin.size());
  std::printf("LiftTracks: %s; result fingerprint %016llx\n",
              lifted.stats.Summary().c_str(),
              static_cast<unsigned long long>(hash));
  // The same tracks with 30% of their points occluded (a seeded pattern): the temporal fill
  // runs, and the sampling meets the positions that it skips.
  lt3d::TrackSet occluded_2d = tracks_2d;
  std::bernoulli_distribution occluded(0.3);
  for (uint8_t& flag : occluded_2d.occluded) flag = occluded(rng);
  lt3d::LiftResult lifted_occluded;
  const double occluded_seconds = BestCpuSeconds(
      [&] { lifted_occluded = lt3d::LiftTracks(seq, occluded_2d, lift_options); });
  report("LiftTracks, 30% occluded", occluded_seconds);
  std::printf("LiftTracks, 30%% occluded: %s\n", lifted_occluded.stats.Summary().c_str());

  double max_abs_diff = 0;
  size_t disagreements = 0, no_depth = 0;
  for (size_t k = 0; k < n; ++k) {
    if (std::isnan(z[k]) != std::isnan(z_naive[k])) {
      ++disagreements;
      continue;
    }
    if (std::isnan(z[k])) {
      ++no_depth;
      continue;
    }
    max_abs_diff = std::max(max_abs_diff, static_cast<double>(std::abs(z[k] - z_naive[k])));
  }
  std::printf(
      "fast vs naive bilinear: max |dz| = %.3g m, validity disagreements %zu, "
      "no depth %zu of %zu\n",
      max_abs_diff,
      disagreements,
      no_depth,
      n);
  return disagreements == 0 && max_abs_diff < 1e-4 ? 0 : 1;
}
