// Metric throughput on one synthetic video of 1,024 tracks x 300 frames (float track-major
// arrays, the TrackSet layout): the seed paper's 3D metrics (strided mode) and TAPVid-3D with
// median scaling, fast kernels on 1 thread and on all threads, next to the straightforward
// reference loops of metrics/reference.h, in track-frames per second. Also checks that fast and
// reference agree. Usage: lt3d_bench_metrics [num_tracks] [num_frames]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <random>
#include <vector>

#include "core/parallel.h"
#include "metrics/reference.h"
#include "metrics/seed3d.h"
#include "metrics/tapvid3d.h"

namespace {

namespace m = lt3d::metrics;

constexpr int kRepeats = 7;

struct Video {
  int n = 0, T = 0;
  std::vector<float> gt, pred;
  std::vector<float> pred_scaled;  // pred at 1.1x the GT scale, for median scaling to undo
  std::vector<uint8_t> gt_occluded, pred_occluded, valid;
  std::vector<int32_t> query_frame;
};

// Smooth random walks 1-6 m in front of the camera, predictions off by a few centimetres with
// 5% drift-away tracks (and a 1.1x scaled copy for TAPVid-3D), 20% occlusion, 5% invalid, queries
// anywhere.
Video MakeVideo(int n, int T, std::mt19937& rng) {
  Video v;
  v.n = n;
  v.T = T;
  const size_t nt = static_cast<size_t>(n) * T;
  v.gt.resize(3 * nt);
  v.pred.resize(3 * nt);
  v.pred_scaled.resize(3 * nt);
  v.gt_occluded.resize(nt);
  v.pred_occluded.resize(nt);
  v.valid.resize(nt);
  v.query_frame.resize(n);
  std::uniform_real_distribution<float> unit(0, 1);
  std::normal_distribution<float> step(0, 0.01f), noise(0, 0.03f);
  for (int i = 0; i < n; ++i) {
    float x = unit(rng) * 2 - 1, y = unit(rng) * 2 - 1, z = 1 + 5 * unit(rng);
    const bool drifts = unit(rng) < 0.05f;
    for (int t = 0; t < T; ++t) {
      const size_t k = static_cast<size_t>(i) * T + t;
      x += step(rng);
      y += step(rng);
      z += step(rng);
      const float drift = drifts ? 0.01f * t : 0.f;
      const float g[3] = {x, y, z};
      for (int d = 0; d < 3; ++d) {
        v.gt[3 * k + d] = g[d];
        v.pred[3 * k + d] = g[d] + noise(rng) + drift;
        v.pred_scaled[3 * k + d] = 1.1f * v.pred[3 * k + d];
      }
      v.gt_occluded[k] = unit(rng) < 0.2f;
      v.pred_occluded[k] = unit(rng) < 0.2f;
      v.valid[k] = unit(rng) < 0.95f;
    }
    v.query_frame[i] = static_cast<int32_t>(unit(rng) * T);
  }
  return v;
}

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double WallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Best of several runs; single-thread runs use this thread's CPU time (descheduling on a shared
// machine does not count), multi-thread runs wall time.
double Best(const std::function<double()>& clock, const std::function<void()>& fn) {
  double best = 1e30;
  for (int r = 0; r < kRepeats; ++r) {
    const double start = clock();
    fn();
    best = std::min(best, clock() - start);
  }
  return best;
}

bool Same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || std::abs(a - b) < 1e-4; }

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1024;
  const int T = argc > 2 ? std::atoi(argv[2]) : 300;
  std::mt19937 rng(11);
  const Video v = MakeVideo(n, T, rng);
  const double track_frames = static_cast<double>(n) * T;

  m::Seed3dInput<float> seed;
  seed.num_tracks = n;
  seed.num_frames = T;
  seed.gt_xyz = v.gt.data();
  seed.pred_xyz = v.pred.data();
  seed.gt_occluded = v.gt_occluded.data();
  seed.pred_occluded = v.pred_occluded.data();
  seed.valid = v.valid.data();
  seed.query_frame = v.query_frame.data();
  m::Seed3dOptions seed_options;
  seed_options.query_mode = lt3d::QueryMode::kStrided;

  m::Tapvid3dInput<float> tap;
  tap.num_tracks = n;
  tap.num_frames = T;
  tap.gt_xyz = v.gt.data();
  tap.pred_xyz = v.pred_scaled.data();
  tap.gt_occluded = v.gt_occluded.data();
  tap.pred_occluded = v.pred_occluded.data();
  tap.valid = v.valid.data();
  tap.query_frame = v.query_frame.data();
  tap.fx = 600;
  tap.fy = 600;
  m::Tapvid3dOptions tap_options;
  tap_options.scaling = m::Tapvid3dScaling::kMedian;

  const int all_threads = lt3d::NumThreads();
  std::printf(
      "metrics throughput, %d tracks x %d frames, best of %d (1 thread: CPU time; %d threads: "
      "wall)\n",
      n,
      T,
      kRepeats,
      all_threads);
  std::printf("%-34s %12s %14s %10s\n", "kernel", "seconds", "M track-fr/s", "vs ref");

  bool agree = true;
  auto run = [&](const char* name,
                 const std::function<double()>& fast,
                 const std::function<double()>& ref) {
    double fast_value = 0, ref_value = 0;
    lt3d::SetNumThreads(1);
    const double ref_s = Best(ThreadCpuSeconds, [&] { ref_value = ref(); });
    const double one_s = Best(ThreadCpuSeconds, [&] { fast_value = fast(); });
    lt3d::SetNumThreads(0);
    const double all_s = Best(WallSeconds, [&] { fast_value = fast(); });
    agree = agree && Same(fast_value, ref_value);
    std::printf("%-34s %12.5f %14.1f %10s\n",
                (std::string(name) + " reference, 1 thread").c_str(),
                ref_s,
                track_frames / ref_s / 1e6,
                "1.0x");
    std::printf("%-34s %12.5f %14.1f %9.1fx\n",
                (std::string(name) + " fast, 1 thread").c_str(),
                one_s,
                track_frames / one_s / 1e6,
                ref_s / one_s);
    std::printf("%-34s %12.5f %14.1f %9.1fx\n",
                (std::string(name) + " fast, " + std::to_string(all_threads) + " threads").c_str(),
                all_s,
                track_frames / all_s / 1e6,
                ref_s / all_s);
    std::printf("  value fast %.9f, reference %.9f\n", fast_value, ref_value);
  };
  run(
      "seed3d strided",
      [&] { return m::ComputeSeed3d(seed, seed_options).delta_avg; },
      [&] { return m::reference::Seed3d(seed, seed_options).delta_avg; });
  run(
      "tapvid3d median",
      [&] { return m::ComputeTapvid3d(tap, tap_options).average_jaccard; },
      [&] { return m::reference::Tapvid3d(tap, tap_options).average_jaccard; });
  std::printf("fast and reference %s\n", agree ? "agree" : "DISAGREE");
  return agree ? 0 : 1;
}
