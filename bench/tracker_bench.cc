// The 3D tracker's measurements (closing-note numbers):
//   lt3d_bench_tracker eval [VIDEOS] [DIR] [FIRST] [POINTS] [ITERATIONS] [CUE]   3D delta_avg / delta_avg_occluded
//        (metrics/seed3d.h, strided queries) on held-out synthetic kubric test videos (seeds kTestSeedBase +
//        FIRST + i; FIRST = -1000000 gives the validation seeds, kValSeedBase + i), the tracker
//        (DIR/track.pt) vs chaining its own stage 1 (DIR/sceneflow.pt), both with POINTS points a frame
//        and ITERATIONS query-pipeline passes (0: the config's), and the tracker without its gate and
//        without its 2D-flow cue; inference frames/s with the videos' 256 queries; compression ratio
//        per level. CUE = SNAP_PX,RADIUS_M,HOLD[,SEEN_PX,SEEN_TOL,HIDDEN_PX[,DIS_PRESET]] sets the cue's
//        parts (tracker::FlowCueOptions static_snap_px, neighbour_radius_m, hold_unseen, seen_still_px,
//        seen_still_tolerance, hidden_still_px, dis_preset; 0,0,0,0,0,0,medium is the eleventh
//        session's cue, 0.5,0.2,1,1.5,0.004,4,medium the thirteenth's).
//        Then REFIND (NCC[,MARGIN,TOLERANCE]), CONFIRM (steps) and RIGID (RADIUS_M[,FLOW_PX]): the
//        cue's steps 10. and 11. and the confirmation of moves; 0 turns each off; then
//        UPSCALE[,VARIATIONAL[,GRADIENT]], the cue's small_frame_upscale (1 turns it off) and its
//        DIS's iteration counts (-1: the preset's); "-" for any argument keeps its default.
//   lt3d_bench_tracker speed [VIDEOS] [DIR] [REPEATS]   inference frames/s and CPU s/frame of the tracker,
//        of the tracker without its 2D-flow cue, and of its stage-1 chaining (the in-process reference)
//        at 2048 and 8192 points a frame, on 1 and 2 LibTorch threads, 256 queries, best of REPEATS.
//   lt3d_bench_tracker memory selective|full [STEPS] [DIR] [POINTS] [SIDE]   peak RSS (VmHWM) of
//        STEPS stage-1 training steps of the cpu config (POINTS points a frame, default the
//        config's; training frames SIDE x SIDE, default the config's 256) with or without selective
//        decoding (one mode per process).
//   lt3d_bench_tracker cloud [SCENES] [POINTS]   median nearest-neighbour spacing of the clouds
//        against the median per-frame motion of moving GT points, on training scenes.
//   lt3d_bench_tracker knn [POINTS] [QUERIES] [REPEATS]   the grid kNN (tracker/model.h Knn, k = 16)
//        against the brute force (KnnBruteForce, the in-process reference) on a 4 x 4 x 1 m cloud:
//        queries near the cloud, and queries 1e3-1e5 m away (the case whose old shell walk visited
//        every empty shell in between); microseconds a query, best of REPEATS, neighbours equal.
//   lt3d_bench_tracker translation global|object [STEPS] [SCENES] [RADIUS]   the stage-1 network
//        fitted to clouds moved by a known vector (tracker::RunTranslationProbe): level-0 error over
//        the error of predicting no motion, per 20 steps.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "baselines/dense_flow.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "metrics/horizon.h"
#include "metrics/seed3d.h"
#include "reports/suite.h"
#include "synth/options.h"
#include "synth/synth.h"
#include "tracker/model.h"
#include "tracker/tracker.h"

namespace {

// CPU seconds of every thread of this process (LibTorch's workers included).
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

long PeakRssKib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

std::string CountsJson(const lt3d::metrics::Seed3dCounts& c) {
  nlohmann::json j;
  j["mask"] = c.mask;
  j["occlusion_correct"] = c.occlusion_correct;
  j["visible"] = c.visible;
  j["occluded"] = c.occluded;
  j["visible_within"] = c.visible_within;
  j["occluded_within"] = c.occluded_within;
  j["survival_sum"] = c.survival_sum;
  j["survival_tracks"] = c.survival_tracks;
  return j.dump();
}

int Eval(int videos, const std::filesystem::path& dir, int first, int points, int iterations, const std::string& cue,
         const std::string& refind, int confirm_after, const std::string& rigid, const std::string& upscale) {
  using namespace lt3d;
  tracker::TrackOptions track_options;
  track_options.checkpoint = dir / "track.pt";
  track_options.num_points = points;
  track_options.refine_iterations = iterations;
  if (!cue.empty()) {
    // SNAP_PX,RADIUS_M,HOLD[,SEEN_PX,SEEN_TOL,HIDDEN_PX]: the flow cue's parts (tracker::FlowCueOptions),
    // as chosen on validation videos; the last three keep their defaults when left out.
    tracker::FlowCueOptions& o = track_options.flow_cue_options;
    int hold = 1;
    char preset[16] = "";
    const int read = std::sscanf(cue.c_str(), "%lf,%lf,%d,%lf,%lf,%lf,%15s", &o.static_snap_px, &o.neighbour_radius_m,
                                 &hold, &o.seen_still_px, &o.seen_still_tolerance, &o.hidden_still_px, preset);
    if (read != 3 && read != 6 && read != 7) {
      throw lt3d::InvalidArgument("CUE: expected SNAP_PX,RADIUS_M,HOLD[,SEEN_PX,SEEN_TOL,HIDDEN_PX[,DIS_PRESET]] (e.g. "
                                  "0.5,0.2,1 or 0.5,0.2,1,1.5,0.004,4,medium), got " + cue);
    }
    if (read == 7) o.dis_preset = lt3d::ParseDisPreset(preset);
    o.hold_unseen = hold != 0;
  }
  if (!refind.empty()) {
    // REFIND_NCC[,MARGIN,TOLERANCE]: the cue's step 10. (tracker::FlowCueOptions; 0 turns it off).
    tracker::FlowCueOptions& o = track_options.flow_cue_options;
    const int read = std::sscanf(refind.c_str(), "%lf,%lf,%lf", &o.refind_min_ncc, &o.refind_margin, &o.refind_tolerance);
    if (read != 1 && read != 3) {
      throw lt3d::InvalidArgument("REFIND: expected NCC[,MARGIN,TOLERANCE] (e.g. 0 or 0.9,0.1,0.01), got " + refind);
    }
  }
  // CONFIRM: FlowCueOptions::confirm_after_held (-1: its default; 0 turns it off).
  if (confirm_after >= 0) track_options.flow_cue_options.confirm_after_held = confirm_after;
  if (!rigid.empty()) {
    // RADIUS_M[,FLOW_PX]: the cue's step 11. (tracker::FlowCueOptions; 0 turns it off).
    tracker::FlowCueOptions& o = track_options.flow_cue_options;
    const int read = std::sscanf(rigid.c_str(), "%lf,%lf", &o.rigid_radius_m, &o.rigid_flow_px);
    if (read != 1 && read != 2) throw lt3d::InvalidArgument("RIGID: expected RADIUS_M[,FLOW_PX] (e.g. 0 or 0.2,2), got " + rigid);
  }
  if (!upscale.empty()) {
    // UPSCALE[,VARIATIONAL[,GRADIENT]]: FlowCueOptions::small_frame_upscale (1 turns it off),
    // small_frame_variational_iterations and dis_gradient_iterations (-1: the preset's).
    tracker::FlowCueOptions& o = track_options.flow_cue_options;
    const int read = std::sscanf(upscale.c_str(), "%lf,%d,%d", &o.small_frame_upscale, &o.small_frame_variational_iterations,
                                 &o.dis_gradient_iterations);
    if (read < 1) throw lt3d::InvalidArgument("UPSCALE: expected F[,VARIATIONAL[,GRADIENT]] (e.g. 1 or 2,0,12), got " + upscale);
  }
  tracker::TrackOptions chain_options = track_options;
  chain_options.checkpoint = dir / "sceneflow.pt";
  chain_options.chain = true;
  tracker::TrackOptions ungated_options = track_options;
  ungated_options.static_gate = false;
  tracker::TrackOptions cueless_options = track_options;
  cueless_options.flow_cue = false;
  tracker::Tracker model(track_options), chain(chain_options), ungated(ungated_options), cueless(cueless_options);
  const bool has_gate = model.Config().static_gate;
  // Per method: seed3d counts (with their moving/static split) and the frames-since-query buckets
  // (metrics/horizon.h), pooled over the videos.
  std::map<std::string, metrics::Seed3dCounts> split;
  std::map<std::string, metrics::HorizonCounts> horizon;
  metrics::Seed3dOptions seed3d;
  seed3d.query_mode = QueryMode::kStrided;
  metrics::Seed3dCounts counts_model, counts_chain, counts_static;
  double seconds = 0;
  long frames = 0;
  std::vector<double> ratio(model.Config().NumLevels(), 0.0);
  for (int i = 0; i < videos; ++i) {
    synth::SynthOptions options = synth::ParsePreset("kubric");
    options.seed = reports::kTestSeedBase + first + i;
    const Sequence sequence = synth::GenerateSequence(options);
    tracker::TrackStats stats;
    const Prediction pred = model.Track(sequence, &stats);
    const Prediction pred_chain = chain.Track(sequence);
    seconds += stats.seconds;
    frames += stats.frames;
    for (size_t l = 0; l < ratio.size(); ++l) ratio[l] += stats.compression_ratio[l] / videos;
    const auto r = metrics::ComputeSeed3d(*sequence.gt, pred.tracks, seed3d);
    const auto rc = metrics::ComputeSeed3d(*sequence.gt, pred_chain.tracks, seed3d);
    // Reference: every query held at its query position, never occluded.
    TrackSet held = pred_chain.tracks;
    for (int q = 0; q < held.num_tracks; ++q) {
      for (int t = 0; t < held.num_frames; ++t) held.Xyz(q, t) = Eigen::Map<const Eigen::Vector3f>(&held.query_xyz[3 * q]);
    }
    counts_static += metrics::ComputeSeed3d(*sequence.gt, held, seed3d).counts;
    metrics::HorizonOptions horizon_options;
    horizon_options.query_mode = seed3d.query_mode;
    auto add_split = [&](const std::string& name, const TrackSet& tracks) {
      horizon[name] += metrics::ComputeHorizon(*sequence.gt, tracks, horizon_options).counts;
      split[name] += metrics::ComputeSeed3d(*sequence.gt, tracks, seed3d).counts;
    };
    add_split("tracker", pred.tracks);
    add_split("chain", pred_chain.tracks);
    add_split("static", held);
    if (has_gate) add_split("tracker_no_gate", ungated.Track(sequence).tracks);
    if (has_gate) add_split("tracker_no_flow_cue", cueless.Track(sequence).tracks);
    std::printf("  %s: of %ld query steps judged moving, the flow cue moved %ld by their flow, %ld by the surface "
                "around, held %ld still and %ld unseen; %ld steps re-found a query at its query point, %ld deferred a move\n",
                sequence.name.c_str(), static_cast<long>(stats.steps_moving), static_cast<long>(stats.steps_flow_cue),
                static_cast<long>(stats.steps_cue_neighbours), static_cast<long>(stats.steps_cue_still),
                static_cast<long>(stats.steps_cue_held), static_cast<long>(stats.steps_refound),
                static_cast<long>(stats.steps_move_deferred));
    counts_model += r.counts;
    counts_chain += rc.counts;
    std::printf("  %s: tracker delta_avg %.4f occ %.4f | chain delta_avg %.4f occ %.4f\n", sequence.name.c_str(),
                r.delta_avg, r.delta_avg_occluded, rc.delta_avg, rc.delta_avg_occluded);
    std::fflush(stdout);
  }
  const auto m = metrics::Seed3dResult::FromCounts(counts_model);
  const auto c = metrics::Seed3dResult::FromCounts(counts_chain);
  const auto h = metrics::Seed3dResult::FromCounts(counts_static);
  std::printf("tracker eval: %d kubric test videos (seeds %lu..), %d threads, %d points/frame, %d passes, 256 queries\n",
              videos, static_cast<unsigned long>(reports::kTestSeedBase + first), NumThreads(), model.Config().num_points,
              model.Config().refine_iterations);
  // Pooled counts, so runs over disjoint seed ranges can be merged.
  std::printf("  counts tracker %s\n  counts chain %s\n", CountsJson(counts_model).c_str(), CountsJson(counts_chain).c_str());
  std::printf("  counts static %s\n", CountsJson(counts_static).c_str());
  std::printf("  tracker : delta_avg %.4f  delta_avg_occluded %.4f  occlusion_accuracy %.4f  survival %.4f\n", m.delta_avg,
              m.delta_avg_occluded, m.occlusion_accuracy, m.survival_rate);
  std::printf("  chaining: delta_avg %.4f  delta_avg_occluded %.4f  survival %.4f\n", c.delta_avg, c.delta_avg_occluded,
              c.survival_rate);
  std::printf("  static  : delta_avg %.4f  delta_avg_occluded %.4f (queries held in place, for reference)\n", h.delta_avg,
              h.delta_avg_occluded);
  std::printf("  moving / static points (GT more than 1 cm from the query point or not):\n");
  for (const auto& [name, counts] : split) {
    const auto r = metrics::Seed3dResult::FromCounts(counts);
    std::printf("    %-16s delta_avg %.4f occ %.4f | moving %.4f occ %.4f (%ld visible) | static %.4f occ %.4f (%ld visible)\n",
                name.c_str(), r.delta_avg, r.delta_avg_occluded, r.delta_avg_by_motion[metrics::kMoving],
                r.delta_avg_occluded_by_motion[metrics::kMoving], static_cast<long>(counts.visible_by_motion[metrics::kMoving]),
                r.delta_avg_by_motion[metrics::kStatic], r.delta_avg_occluded_by_motion[metrics::kStatic],
                static_cast<long>(counts.visible_by_motion[metrics::kStatic]));
  }
  std::printf("  against frames since the query (metrics/horizon.h), buckets 1-3 / 4-7 / 8-15 / 16-31:\n");
  for (const auto& [name, counts] : horizon) {
    const auto r = metrics::HorizonResult::FromCounts(counts);
    for (const int motion : {metrics::kMoving, metrics::kStatic}) {
      std::printf("    %-16s %-7s error (m)", name.c_str(), metrics::MotionClassName(motion));
      for (int b = 0; b < 4; ++b) std::printf(" %.4f", r.error_m[b][motion]);
      std::printf(" | delta_avg");
      for (int b = 0; b < 4; ++b) std::printf(" %.4f", r.delta_avg[b][motion]);
      std::printf(" (%ld visible)\n", static_cast<long>(counts.cells[0][motion].visible + counts.cells[1][motion].visible +
                                                       counts.cells[2][motion].visible + counts.cells[3][motion].visible));
    }
  }
  std::printf("  inference: %.2f frames/s (forward + backward passes, %ld frame steps)\n", frames / seconds, frames);
  std::printf("  compression ratio per level (inference, points before / decoded):");
  for (double r : ratio) std::printf(" %.2f", r);
  std::printf("\n");
  return 0;
}

// The scale of the cpu config's input against the motion it must see: the median distance from a
// cloud point to its nearest neighbour (the clouds inference builds, num_points a frame) and the
// median per-frame motion of the GT track points that move (> 1 cm), on `scenes` training scenes.
int Cloud(int scenes, int points) {
  using namespace lt3d;
  const tracker::TrackerConfig config = tracker::TrackerConfig::Preset("cpu");
  const int n = points > 0 ? points : config.num_points;
  std::vector<double> spacing, motion;
  long moving = 0, visible = 0;
  for (int s = 0; s < scenes; ++s) {
    synth::SynthOptions options = synth::ParsePreset("kubric");
    options.seed = reports::kTrainSeedBase + s;
    options.width = config.train_width;
    options.height = config.train_height;
    const Sequence seq = synth::GenerateSequence(options);
    for (int t = 0; t + 1 < seq.NumFrames(); t += 6) {
      const tracker::FrameCloud cloud = tracker::MakeFrameCloud(seq.Frame(t), seq.cameras[t], n, 7 + t);
      for (Eigen::Index i = 0; i < cloud.xyz.rows(); ++i) {
        double best = 1e30;
        for (Eigen::Index j = 0; j < cloud.xyz.rows(); ++j) {
          if (j != i) best = std::min(best, static_cast<double>((cloud.xyz.row(i) - cloud.xyz.row(j)).squaredNorm()));
        }
        spacing.push_back(std::sqrt(best));
      }
    }
    const TrackSet& gt = *seq.gt;
    for (int q = 0; q < gt.num_tracks; ++q) {
      for (int t = 0; t + 1 < gt.num_frames; ++t) {
        if (gt.Occluded(q, t) || gt.Occluded(q, t + 1)) continue;
        ++visible;
        const double d = (gt.Xyz(q, t + 1) - gt.Xyz(q, t)).norm();
        if (d > 0.01) {
          ++moving;
          motion.push_back(d);
        }
      }
    }
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  std::printf("tracker cloud: %d train scenes, %d points a frame (%dx%d): median nearest-neighbour distance %.3f m; "
              "%.1f%% of visible GT track steps move > 1 cm, median motion %.3f m a frame\n",
              scenes, n, config.train_width, config.train_height, median(spacing), 100.0 * moving / visible,
              median(motion));
  return 0;
}

int Translation(bool object, int steps, int scenes, double radius) {
  lt3d::tracker::TranslationProbeOptions options;
  options.object = object;
  options.steps = steps;
  options.scenes = scenes;
  options.radius_m = radius;
  const lt3d::tracker::TranslationProbeResult r = lt3d::tracker::RunTranslationProbe(options);
  std::printf("tracker translation probe (%s, %d scenes, radius %.2f m): level-0 error / error of no motion\n",
              object ? "object: points within 1 m move" : "global: the whole cloud moves", scenes, radius);
  for (size_t i = 0; i < r.step.size(); ++i) {
    std::printf("  step %4d  error %.4f m  no motion %.4f m  ratio %.3f\n", r.step[i], r.error_m[i], r.static_error_m[i],
                r.error_m[i] / r.static_error_m[i]);
  }
  const size_t last = std::min<size_t>(5, r.step.size());
  double e = 0, z = 0;
  for (size_t i = r.step.size() - last; i < r.step.size(); ++i) e += r.error_m[i], z += r.static_error_m[i];
  std::printf("  ratio over the last %zu windows %.3f; %.2f s/step\n", last, e / z, r.seconds / steps);
  return 0;
}

int Memory(bool selective, int steps, const std::filesystem::path& dir, int points, int side) {
  using namespace lt3d;
  tracker::TrainOptions options;
  options.config = tracker::TrackerConfig::Preset("cpu");
  options.config.selective_decoding = selective;
  if (points > 0) options.config.num_points = points;
  // A frame holds at most width x height points: larger counts need larger training frames.
  if (side > 0) options.config.train_width = options.config.train_height = side;
  if (options.config.num_points > options.config.train_width * options.config.train_height) {
    std::fprintf(stderr, "lt3d_bench_tracker memory: %d points do not fit a %dx%d frame (give a larger SIDE)\n",
                 options.config.num_points, options.config.train_width, options.config.train_height);
    return 2;
  }
  options.steps = steps;
  options.val_scenes = 0;
  options.log_every = steps;
  options.checkpoint_every = steps + 1;
  options.out_dir = dir;
  const long before = PeakRssKib();
  const tracker::TrainSummary summary = tracker::Train(options);
  std::printf("tracker memory (%s decoding, %d points, %dx%d frames): %d stage-1 steps, %.2f s/step, peak RSS %.1f MiB (before training %.1f MiB)\n",
              selective ? "selective" : "full", options.config.num_points, options.config.train_width,
              options.config.train_height, summary.steps, summary.seconds / summary.steps, PeakRssKib() / 1024.0,
              before / 1024.0);
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace

// Inference speed of the tracker against its own stage-1 chaining (the reference, run in the same
// process on the same videos): frames/s (forward + backward passes) and thread CPU seconds per frame
// at each point count and LibTorch thread count, on `videos` held-out kubric test videos with
// their 256 queries. The fastest of `repeats` runs per cell (the machine is shared).
int Speed(int videos, const std::filesystem::path& dir, int repeats) {
  using namespace lt3d;
  std::vector<Sequence> sequences;
  for (int i = 0; i < videos; ++i) {
    synth::SynthOptions options = synth::ParsePreset("kubric");
    options.seed = reports::kTestSeedBase + i;
    sequences.push_back(synth::GenerateSequence(options));
  }
  std::printf("tracker speed: %d kubric test videos (%d frames, 256 queries), best of %d runs\n", videos,
              sequences.front().NumFrames(), repeats);
  std::printf("  %-7s %-8s %14s %14s %14s %14s %12s\n", "points", "threads", "tracker fr/s", "no-cue fr/s", "chain fr/s",
              "tracker/chain", "cpu s/frame");
  for (const int points : {2048, 8192}) {
    for (const int threads : {1, 2}) {
      SetNumThreads(threads);
      // 0: the tracker, 1: its stage-1 chaining, 2: the tracker without the 2D-flow cue.
      double best[3] = {0, 0, 0}, cpu_per_frame = 0;
      for (int variant = 0; variant < 3; ++variant) {
        const bool chain = variant == 1;
        tracker::TrackOptions options;
        options.checkpoint = dir / (chain ? "sceneflow.pt" : "track.pt");
        options.chain = chain;
        options.flow_cue = variant != 2;
        options.num_points = points;
        options.threads = threads;
        tracker::Tracker model(options);
        for (int r = 0; r < repeats; ++r) {
          double seconds = 0;
          long frames = 0;
          const double cpu0 = ProcessCpuSeconds();
          for (const auto& sequence : sequences) {
            tracker::TrackStats stats;
            model.Track(sequence, &stats);
            seconds += stats.seconds;
            frames += stats.frames;
          }
          const double rate = frames / seconds;
          if (rate > best[variant]) {
            best[variant] = rate;
            if (variant == 0) cpu_per_frame = (ProcessCpuSeconds() - cpu0) / frames;
          }
        }
      }
      std::printf("  %-7d %-8d %14.2f %14.2f %14.2f %14.2f %12.3f\n", points, threads, best[0], best[2], best[1],
                  best[0] / best[1], cpu_per_frame);
      std::fflush(stdout);
    }
  }
  return 0;
}

// The grid kNN against the brute force on one cloud, near and far queries (see the header).
int KnnBench(int points, int queries, int repeats) {
  torch::manual_seed(5);
  torch::Tensor ref = torch::rand({points, 3}) * 4 - 2;
  ref.select(1, 2).mul_(0.25);
  const torch::Tensor near = torch::rand({queries, 3}) * 5 - 2.5;
  const torch::Tensor direction = torch::randn({queries, 3});
  const torch::Tensor far =
      direction / direction.norm(2, 1, true) * torch::pow(10.0, torch::rand({queries, 1}) * 2 + 3);
  std::printf("grid kNN against brute force, %d points, %d queries, k 16, 1 thread, best of %d\n", points,
              queries, repeats);
  std::printf("  %-16s %14s %15s %11s %s\n", "queries", "grid us/query", "brute us/query", "brute/grid", "same");
  const std::pair<const char*, torch::Tensor> sets[] = {{"near the cloud", near}, {"1e3-1e5 m away", far}};
  for (const auto& [name, query] : sets) {
    double best_grid = 1e300, best_brute = 1e300;
    torch::Tensor grid, brute;
    for (int r = 0; r < repeats; ++r) {
      double t0 = ProcessCpuSeconds();
      grid = lt3d::tracker::Knn(query, ref, 16);
      best_grid = std::min(best_grid, ProcessCpuSeconds() - t0);
      t0 = ProcessCpuSeconds();
      brute = lt3d::tracker::KnnBruteForce(query, ref, 16);
      best_brute = std::min(best_brute, ProcessCpuSeconds() - t0);
    }
    std::printf("  %-16s %14.2f %15.2f %11.2f %s\n", name, 1e6 * best_grid / queries, 1e6 * best_brute / queries,
                best_brute / best_grid, torch::equal(grid, brute) ? "yes" : "NO");
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    lt3d::SetQuiet(true);
    // One worker thread: LibTorch's OpenMP pool spin-waits, which costs more than it gives on a
    // shared 2-core machine; run several processes (disjoint FIRST ranges) instead.
    lt3d::SetNumThreads(1);
    const std::string mode = argc > 1 ? argv[1] : "eval";
    if (mode == "eval") {
      // "-" for an argument keeps its default.
      auto text = [&](int i) { return argc > i && std::string(argv[i]) != "-" ? std::string(argv[i]) : std::string(); };
      auto number = [&](int i, int fallback) { return text(i).empty() ? fallback : std::stoi(text(i)); };
      return Eval(number(2, 20), text(3).empty() ? lt3d::tracker::DefaultCheckpoint().parent_path() : std::filesystem::path(text(3)),
                  number(4, 0), number(5, 0), number(6, 0), text(7), text(8), number(9, -1), text(10), text(11));
    }
    if (mode == "speed") {
      return Speed(argc > 2 ? std::stoi(argv[2]) : 2,
                   argc > 3 ? std::filesystem::path(argv[3]) : lt3d::tracker::DefaultCheckpoint().parent_path(),
                   argc > 4 ? std::stoi(argv[4]) : 2);
    }
    if (mode == "knn") {
      torch::set_num_threads(1);
      return KnnBench(argc > 2 ? std::stoi(argv[2]) : 8192, argc > 3 ? std::stoi(argv[3]) : 2048,
                      argc > 4 ? std::stoi(argv[4]) : 5);
    }
    if (mode == "cloud") return Cloud(argc > 2 ? std::stoi(argv[2]) : 4, argc > 3 ? std::stoi(argv[3]) : 0);
    if (mode == "translation" && argc > 2) {
      return Translation(std::string(argv[2]) == "object", argc > 3 ? std::stoi(argv[3]) : 400,
                         argc > 4 ? std::stoi(argv[4]) : 4, argc > 5 ? std::stod(argv[5]) : 0.3);
    }
    if (mode == "memory" && argc > 2) {
      return Memory(std::string(argv[2]) == "selective", argc > 3 ? std::stoi(argv[3]) : 10,
                    argc > 4 ? argv[4] : "/tmp/lt3d_tracker_memory", argc > 5 ? std::stoi(argv[5]) : 0,
                    argc > 6 ? std::stoi(argv[6]) : 0);
    }
    std::fprintf(stderr, "usage: lt3d_bench_tracker eval [VIDEOS] [DIR] [FIRST] [POINTS] [ITERATIONS] [SNAP_PX,RADIUS_M,HOLD] [REFIND_NCC[,MARGIN,TOL]] [CONFIRM] [RIGID_M[,FLOW_PX]] [UPSCALE[,VARIATIONAL[,GRADIENT]]] | speed [VIDEOS] [DIR] [REPEATS] | memory selective|full [STEPS] [DIR] [POINTS] [SIDE] | knn [POINTS] [QUERIES] [REPEATS] | cloud [SCENES] [POINTS] | translation global|object [STEPS] [SCENES] [RADIUS]\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lt3d_bench_tracker: %s\n", e.what());
    return 1;
  }
}
