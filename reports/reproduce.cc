#include "reports/reproduce.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "baselines/neural_flow.h"
#include "baselines/registry.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5_io.h"
#include "core/progress.h"
#include "lifting/depth_sampling.h"
#include "lifting/lift.h"
#include "metrics/aggregate.h"
#include "metrics/seed3d.h"
#include "reports/evaluate.h"
#include "reports/paper_tables.h"
#include "reports/renders.h"
#include "reports/report_html.h"
#include "synth/synth.h"
#ifdef LT3D_HAVE_TRACKER
#include "tracker/tracker.h"
#endif

namespace lt3d::reports {
namespace fs = std::filesystem;

std::string ReproduceOptions::Validate() const {
  if (out_dir.empty()) return "the output folder must not be empty";
  if (interps.empty()) return "at least one depth interpolation is needed";
  for (const auto& i : interps) {
    if (i != "bilinear" && i != "nearest" && i != "edge-aware") {
      return fmt::format("unknown interpolation '{}' (bilinear, nearest, edge-aware)", i);
    }
  }
  for (const auto& t : trackers_2d) {
    const BaselineInfo info = FindBaseline(t);
    if (!info.lifts_2d || info.needs_pred2d) return fmt::format("'{}' is not a built-in 2D tracker", t);
    if (!info.unavailable.empty()) return info.unavailable;
  }
  for (const auto& m : methods_3d) {
    const BaselineInfo info = FindBaseline(m);
    if (info.lifts_2d) return fmt::format("'{}' is a 2D tracker, not a 3D method", m);
    if (!info.unavailable.empty()) return info.unavailable;
  }
  if (bootstrap_resamples < 0) return "bootstrap resamples must be >= 0";
  for (const auto& e : sceneflow_estimators) {
    if (e != "nsfp" && e != "fastnsf") return fmt::format("unknown scene-flow estimator '{}' (nsfp, fastnsf)", e);
  }
  if (sceneflow_iterations <= 0) return "scene-flow iterations must be positive";
  return EffectiveSuite().Validate();
}

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Generates (or finds cached) one synthetic test file.
DataEntry MakeData(const SuiteEntry& entry, const fs::path& data_dir, bool force) {
  DataEntry d;
  d.role = entry.role;
  d.name = entry.options.SequenceName();
  d.path = data_dir / entry.role / (d.name + ".h5");
  if (!force && fs::exists(d.path) && IsLt3dHdf5(d.path)) {
    d.cached = true;
    if (entry.role == "flyingthings") {
      d.num_tracks = static_cast<int>(ReadSceneFlowPairsHdf5(d.path).size());
    } else {
      const TrackSet gt = ReadTrackSetHdf5(d.path);
      d.num_frames = gt.num_frames;
      d.num_tracks = gt.num_tracks;
    }
    return d;
  }
  if (entry.role == "flyingthings") {
    auto pairs = synth::GenerateSceneFlowPairs(entry.options);
    WriteSceneFlowPairsHdf5(d.path, pairs);
    d.num_tracks = static_cast<int>(pairs.size());
  } else {
    Sequence seq = synth::GenerateSequence(entry.options);
    WriteSequenceHdf5(d.path, seq);
    d.num_frames = seq.NumFrames();
    d.num_tracks = seq.gt ? seq.gt->num_tracks : 0;
  }
  return d;
}

fs::path PredictionPath(const fs::path& out, const std::string& method, const DataEntry& d) {
  return out / "predictions" / method / d.role / (d.name + ".h5");
}

// Runs one 2D tracker on one video and lifts it with every interpolation (one 2D run, several
// liftings). Returns the number of prediction files written.
int Run2dTracker(const std::string& tracker, const DataEntry& d, const ReproduceOptions& o) {
  std::vector<std::string> todo;
  for (const auto& in : o.interps) {
    if (o.force || !fs::exists(PredictionPath(o.out_dir, tracker + "+" + in, d))) todo.push_back(in);
  }
  if (todo.empty()) return 0;
  const Sequence seq = ReadSequenceHdf5(d.path);
  BaselineOptions bo;
  bo.lift.sampling.interp = ParseInterp(todo.front());
  const BaselineResult first = RunBaseline(tracker, seq, bo);
  for (const auto& in : todo) {
    const std::string id = tracker + "+" + in;
    Prediction pred;
    if (in == todo.front()) {
      pred = first.prediction;
      pred.method = id;
    } else {
      LiftOptions lo = bo.lift;
      lo.sampling.interp = ParseInterp(in);
      pred = LiftTracks(seq, first.tracks_2d, lo).AsPrediction(id);
    }
    Hdf5WriteOptions wo;
    wo.query_mode = seq.query_mode;
    WritePredictionHdf5(PredictionPath(o.out_dir, id, d), pred, d.name, wo);
  }
  return static_cast<int>(todo.size());
}

int Run3dMethod(const std::string& method, const DataEntry& d, const ReproduceOptions& o) {
  const fs::path path = PredictionPath(o.out_dir, method, d);
  if (!o.force && fs::exists(path)) return 0;
  const Sequence seq = ReadSequenceHdf5(d.path);
  BaselineResult r = RunBaseline(method, seq, BaselineOptions{});
  r.prediction.method = method;
  Hdf5WriteOptions wo;
  wo.query_mode = seq.query_mode;
  WritePredictionHdf5(path, r.prediction, d.name, wo);
  return 1;
}

#ifdef LT3D_HAVE_TRACKER
// The tracker's checkpoint for this run: retrained into DIR/model, given, or the shipped one.
fs::path TrackerCheckpoint(const ReproduceOptions& o) {
  if (o.retrain) return o.out_dir / "model" / "track.pt";
  return o.checkpoint.empty() ? tracker::DefaultCheckpoint() : o.checkpoint;
}

void Retrain(const ReproduceOptions& o) {
  const fs::path dir = o.out_dir / "model";
  if (!o.force && fs::exists(dir / "track.pt")) return;
  for (const std::string stage : {"sceneflow", "track"}) {
    tracker::TrainOptions to;
    to.stage = stage;
    to.config = tracker::TrackerConfig::Preset("cpu");
    to.out_dir = dir;
    tracker::Train(to);
  }
}

int RunTrackerMethod(const std::string& method, tracker::Tracker& tr, const DataEntry& d, const ReproduceOptions& o) {
  const fs::path path = PredictionPath(o.out_dir, method, d);
  if (!o.force && fs::exists(path)) return 0;
  const Sequence seq = ReadSequenceHdf5(d.path);
  Prediction pred = tr.Track(seq);
  pred.method = method;
  Hdf5WriteOptions wo;
  wo.query_mode = seq.query_mode;
  WritePredictionHdf5(path, pred, d.name, wo);
  return 1;
}
#endif

// Fits a neural scene-flow estimator to every pair of one flyingthings file and writes the pairs
// with the estimated flow (a scene-flow HDF5 that Evaluate scores against the GT pairs).
int RunSceneFlowEstimator(const std::string& name, const DataEntry& d, const ReproduceOptions& o) {
  const fs::path path = PredictionPath(o.out_dir, name, d);
  if (!o.force && fs::exists(path)) return 0;
  std::vector<SceneFlowPair> pairs = ReadSceneFlowPairsHdf5(d.path);
  NeuralFlowOptions no;
  no.max_iterations = o.EffectiveSceneFlowIterations();
  no.seed = o.seed;
  const auto flows = EstimateSceneFlow(name, pairs, no);
  for (size_t i = 0; i < pairs.size(); ++i) pairs[i].flow = flows[i];
  WriteSceneFlowPairsHdf5(path, pairs);
  return 1;
}

std::map<std::string, SummaryValue> ToSummaries(const metrics::AggregateResult& agg) {
  std::map<std::string, SummaryValue> out;
  for (const auto& [name, m] : agg.metrics) out[name] = {m.mean, m.ci_low, m.ci_high, m.num_videos};
  return out;
}

// 2D δavg over GT-occluded points (the paper's "2D δavg occ"): TAP-Vid's pts_within (256x256
// units, strict squared distance) restricted to evaluation-mask points that are occluded in GT.
double Delta2dOccluded(const TrackSet& gt, const TrackSet& pred, int width, int height) {
  const double sx = 256.0 / width, sy = 256.0 / height;
  const double thresholds[] = {1, 2, 4, 8, 16};
  long counted = 0;
  long within[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < gt.num_tracks; ++i) {
    const int q = gt.query_frame[i];
    if (q < 0) continue;
    for (int t = 0; t < gt.num_frames; ++t) {
      if (t == q || !gt.Valid(i, t) || !gt.Occluded(i, t)) continue;
      ++counted;
      const auto g = gt.Uv(i, t);
      const auto p = pred.Uv(i, t);
      const double dx = (p.x() - g.x()) * sx, dy = (p.y() - g.y()) * sy;
      const double d2 = dx * dx + dy * dy;
      for (int k = 0; k < 5; ++k) within[k] += (std::isfinite(d2) && d2 < thresholds[k] * thresholds[k]) ? 1 : 0;
    }
  }
  if (counted == 0) return std::nan("");
  double sum = 0;
  for (long w : within) sum += static_cast<double>(w) / counted;
  return sum / 5;
}

// The odyssey windows (first 128 / 512 frames, full) of one method: seed3d SR and δavg per video.
std::map<std::string, SummaryValue> OdysseyWindows(const std::string& method, const std::vector<DataEntry>& videos,
                                                   const ReproduceOptions& o) {
  std::vector<metrics::MetricMap> per_video;
  for (const auto& d : videos) {
    const TrackSet gt = ReadTrackSetHdf5(d.path);
    const Prediction pred = ReadPredictionHdf5(PredictionPath(o.out_dir, method, d));
    metrics::MetricMap values;
    for (const std::string w : {"128", "512", "full"}) {
      const int frames = w == "full" ? gt.num_frames : std::stoi(w);
      if (frames > gt.num_frames) continue;  // the window does not exist in this video
      const TrackSet g = gt.Window(0, frames);
      const TrackSet p = pred.tracks.Window(0, frames);
      metrics::Seed3dOptions so;
      so.query_mode = QueryMode::kFirst;
      const auto r = metrics::ComputeSeed3d(g, p, so);
      values["survival_rate_" + w] = r.survival_rate;
      values["delta_avg_" + w] = r.delta_avg;
    }
    per_video.push_back(values);
  }
  metrics::AggregateOptions ao;
  ao.bootstrap_resamples = o.bootstrap_resamples;
  ao.seed = o.seed;
  return ToSummaries(metrics::AggregateVideos(per_video, {}, ao));
}

std::map<std::string, SummaryValue> Occluded2d(const std::string& method, const std::vector<DataEntry>& videos,
                                               const ReproduceOptions& o) {
  std::vector<metrics::MetricMap> per_video;
  for (const auto& d : videos) {
    const Sequence seq = ReadSequenceHdf5(d.path);
    const Prediction pred = ReadPredictionHdf5(PredictionPath(o.out_dir, method, d));
    TrackSet pred_uv = pred.tracks;
    // 3D methods may carry no uv: project their xyz into the original cameras.
    for (int i = 0; i < pred_uv.num_tracks; ++i) {
      for (int t = 0; t < pred_uv.num_frames; ++t) {
        auto uv = pred_uv.Uv(i, t);
        if (std::isfinite(uv.x()) && std::isfinite(uv.y()) && !(uv.x() == 0 && uv.y() == 0)) continue;
        const Eigen::Vector3d x_in_cam = seq.cameras[t].cam_from_world * pred_uv.Xyz(i, t).cast<double>();
        if (x_in_cam.z() <= 0) {
          uv.setConstant(std::nanf(""));
        } else {
          uv = seq.cameras[t].intrinsics.Project(x_in_cam).cast<float>();
        }
      }
    }
    per_video.push_back({{"delta_avg_occluded_2d", Delta2dOccluded(*seq.gt, pred_uv, seq.width, seq.height)}});
  }
  metrics::AggregateOptions ao;
  ao.bootstrap_resamples = o.bootstrap_resamples;
  ao.seed = o.seed;
  return ToSummaries(metrics::AggregateVideos(per_video, {}, ao));
}

}  // namespace

nlohmann::json ReproduceResult::ToJson() const {
  nlohmann::json j;
  j["schema"] = "lt3d-reproduce-1";
  j["seconds"] = seconds;
  for (const auto& d : data) {
    j["data"].push_back({{"role", d.role},
                         {"name", d.name},
                         {"path", d.path.string()},
                         {"num_frames", d.num_frames},
                         {"num_tracks_or_pairs", d.num_tracks},
                         {"cached", d.cached}});
  }
  for (const auto& s : stages) j["stages"].push_back({{"name", s.name}, {"ran", s.ran}, {"note", s.note}});
  nlohmann::json methods = nlohmann::json::object();
  for (const auto& [method, roles] : summaries) {
    for (const auto& [role, families] : roles) {
      for (const auto& [family, metrics] : families) {
        for (const auto& [name, v] : metrics) {
          methods[method][role][family][name] = {
              {"mean", Num(v.mean)}, {"ci_low", Num(v.ci_low)}, {"ci_high", Num(v.ci_high)}, {"num_videos", v.num_videos}};
        }
      }
    }
  }
  j["methods"] = methods;
  for (const auto& t : tables) j["tables"].push_back(t.ToJson());
  return j;
}

std::string ReproduceResult::Summary() const {
  std::string out;
  int cached = 0;
  for (const auto& d : data) cached += d.cached ? 1 : 0;
  out += fmt::format("data: {} synthetic test files ({} reused from cache)\n", data.size(), cached);
  for (const auto& s : stages) out += fmt::format("  [{}] {}: {}\n", s.ran ? "done" : "----", s.name, s.note);
  for (const auto& [method, roles] : summaries) {
    auto r = roles.find("kubric");
    if (r == roles.end()) continue;
    auto f = r->second.find("seed3d");
    if (f == r->second.end()) continue;
    auto get = [&](const char* k) {
      auto v = f->second.find(k);
      return v == f->second.end() ? std::nan("") : v->second.mean;
    };
    out += fmt::format("  kubric 3D  {:<28} OA {:>5}  δavg {:>5}  δavg occ {:>5}\n", method,
                       FormatValue(get("occlusion_accuracy"), true), FormatValue(get("delta_avg"), true),
                       FormatValue(get("delta_avg_occluded"), true));
  }
  out += fmt::format("total {:.1f} s\n", seconds);
  return out;
}

ReproduceResult RunReproduce(const ReproduceOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "reproduce: {}", why);
  const auto start = std::chrono::steady_clock::now();
  ReproduceResult result;
  const fs::path& out = options.out_dir;

  // 1. Data.
  const auto suite = SyntheticTestSuite(options.EffectiveSuite());
  {
    Progress progress("synthetic data", static_cast<long>(suite.size()));
    for (const auto& entry : suite) {
      result.data.push_back(MakeData(entry, out / "data", options.force));
      progress.Tick();
    }
  }
  result.stages.push_back({"synthetic data", true, fmt::format("{} test files under {}", suite.size(), (out / "data").string())});
  std::map<std::string, std::vector<DataEntry>> by_role;
  for (const auto& d : result.data) by_role[d.role].push_back(d);
  const std::vector<std::string> track_roles = {"kubric", "odyssey"};

  // 2. Methods.
  std::vector<std::string> methods;
  for (const auto& t : options.trackers_2d) {
    for (const auto& in : options.interps) methods.push_back(t + "+" + in);
  }
  for (const auto& m : options.methods_3d) methods.push_back(m);
  // The tracker's methods, or why they do not run.
  std::vector<std::string> tracker_methods;
  std::string tracker_absent, tracker_checkpoint;
#ifdef LT3D_HAVE_TRACKER
  if (!options.run_tracker) {
    tracker_absent = "not run by default (CPU inference at about 1.5 frames/s); run lt3d reproduce --tracker";
  } else {
    if (options.retrain) Retrain(options);
    const fs::path checkpoint = TrackerCheckpoint(options);
    if (fs::exists(checkpoint)) {
      tracker_methods = {"chain-model", "tracker"};
      tracker_checkpoint = checkpoint.string();
    } else {
      tracker_absent = fmt::format("no checkpoint at {} (train one: lt3d reproduce --retrain)", checkpoint.string());
    }
  }
#else
  tracker_absent = "this build has no LibTorch (configured with -DLT3D_WITH_TORCH=OFF)";
#endif
  for (const auto& m : tracker_methods) methods.push_back(m);
  {
    long jobs = 0;
    for (const auto& role : track_roles) {
      jobs += static_cast<long>(by_role[role].size() *
                                (options.trackers_2d.size() + options.methods_3d.size() + tracker_methods.size()));
    }
    Progress progress("methods", jobs);
    int written = 0;
#ifdef LT3D_HAVE_TRACKER
    std::map<std::string, std::unique_ptr<tracker::Tracker>> trackers;
    for (const auto& m : tracker_methods) {
      tracker::TrackOptions to;
      to.chain = m == "chain-model";
      // Chaining is the stage-1 network (sceneflow.pt beside track.pt): stage 2 also retrains
      // the stage-1 query pipeline, so chaining track.pt would be neither baseline.
      to.checkpoint = TrackerCheckpoint(options);
      if (to.chain) to.checkpoint = to.checkpoint.parent_path() / "sceneflow.pt";
      trackers[m] = std::make_unique<tracker::Tracker>(to);
    }
#endif
    for (const auto& role : track_roles) {
      for (const auto& d : by_role[role]) {
        for (const auto& t : options.trackers_2d) {
          written += Run2dTracker(t, d, options);
          progress.Tick();
        }
        for (const auto& m : options.methods_3d) {
          written += Run3dMethod(m, d, options);
          progress.Tick();
        }
#ifdef LT3D_HAVE_TRACKER
        for (const auto& m : tracker_methods) {
          written += RunTrackerMethod(m, *trackers[m], d, options);
          progress.Tick();
        }
#endif
      }
    }
    progress.Finish();
    result.stages.push_back({"methods", true,
                             fmt::format("{} methods x {} videos ({} predictions computed, the rest cached)",
                                         methods.size(), by_role["kubric"].size() + by_role["odyssey"].size(), written)});
  }

  // 3. Metrics.
  std::string per_video_csv = "method,role,video,family,metric,value\n";
  {
    Progress progress("metrics", static_cast<long>(methods.size() * track_roles.size()));
    for (const auto& method : methods) {
      for (const auto& role : track_roles) {
        progress.Tick();
        if (by_role[role].empty()) continue;
        EvalOptions eo;
        eo.gt_spec = "hdf5:" + (out / "data" / role).string();
        eo.pred = out / "predictions" / method / role;
        eo.families = role == "kubric" ? std::vector<MetricFamily>{MetricFamily::kSeed3d, MetricFamily::kTapvid2d,
                                                                   MetricFamily::kTapvid3d, MetricFamily::kNovelView}
                                       : std::vector<MetricFamily>{MetricFamily::kSeed3d, MetricFamily::kPointOdyssey};
        eo.bootstrap_resamples = options.bootstrap_resamples;
        eo.seed = options.seed;
        eo.out = out / "metrics" / method / role / "results.json";
        const EvalResult er = Evaluate(eo);
        for (const auto& f : er.families) result.summaries[method][role][f.family] = ToSummaries(f.aggregate);
        if (role == "kubric") {
          for (const auto& v : er.videos) {
            auto fam = v.families.find("seed3d");
            if (fam == v.families.end()) continue;
            auto it = fam->second.find("delta_avg");
            if (it != fam->second.end()) result.kubric_delta_avg_per_video[method].push_back(it->second);
          }
        }
        if (role == "kubric") result.summaries[method][role]["tapvid2d_occluded"] = Occluded2d(method, by_role[role], options);
        if (role == "odyssey") result.summaries[method][role]["odyssey_windows"] = OdysseyWindows(method, by_role[role], options);
        // Long format (one row per value) so videos of every role and family share one header.
        for (const auto& v : er.videos) {
          for (const auto& [family, values] : v.families) {
            for (const auto& [name, value] : values) {
              per_video_csv += fmt::format("{},{},{},{},{},{}\n", method, role, v.video, family, name,
                                           std::isfinite(value) ? fmt::format("{:.17g}", value) : std::string());
            }
          }
        }
      }
    }
    progress.Finish();
    result.stages.push_back({"metrics", true, fmt::format("seed3d, tapvid2d, tapvid3d, novel view on kubric; seed3d windows and pips2 on odyssey; per method under {}", (out / "metrics").string())});
  }
  // 3b. Scene flow on the flyingthings pairs.
  std::vector<std::string> sceneflow_run;
  if (!options.run_sceneflow) {
    result.stages.push_back({"scene flow", false, "not run by default (about a CPU minute per 100-iteration fit); run lt3d reproduce --sceneflow"});
  } else if (!HasNeuralSceneFlow()) {
    result.stages.push_back({"scene flow", false, "this build has no LibTorch, so no neural scene-flow estimator"});
  } else if (!by_role["flyingthings"].empty()) {
    Progress progress("scene flow", static_cast<long>(options.sceneflow_estimators.size() * by_role["flyingthings"].size()));
    for (const auto& est : options.sceneflow_estimators) {
      for (const auto& d : by_role["flyingthings"]) {
        RunSceneFlowEstimator(est, d, options);
        progress.Tick();
      }
      EvalOptions eo;
      eo.gt_spec = "hdf5:" + (out / "data" / "flyingthings").string();
      eo.pred = out / "predictions" / est / "flyingthings";
      eo.families = {MetricFamily::kSceneFlow};
      eo.bootstrap_resamples = options.bootstrap_resamples;
      eo.seed = options.seed;
      eo.out = out / "metrics" / est / "flyingthings" / "results.json";
      const EvalResult er = Evaluate(eo);
      for (const auto& f : er.families) result.summaries[est]["flyingthings"][f.family] = ToSummaries(f.aggregate);
      sceneflow_run.push_back(est);
    }
    progress.Finish();
    result.stages.push_back({"scene flow", true,
                             fmt::format("{} on {} flyingthings files, {} iterations per pair", fmt::join(sceneflow_run, ", "),
                                         by_role["flyingthings"].size(), options.EffectiveSceneFlowIterations())});
  }
  result.stages.push_back({"3D tracker", !tracker_methods.empty(),
                           tracker_methods.empty() ? tracker_absent : "tracker (checkpoint " + tracker_checkpoint + ") and chain-model (sceneflow.pt beside it)"});

  // 4. Tables.
  TableContext ctx;
  const auto suite_options = options.EffectiveSuite();
  ctx.data["kubric"] = fmt::format("synthetic kubric test split (seeds {}+, 24 frames, 256x256)", kTestSeedBase);
  ctx.data["odyssey"] = fmt::format("synthetic odyssey test split (seeds {}+, {} frames, 480x270)", kTestSeedBase,
                                    suite_options.odyssey_frames);
  ctx.data["flyingthings"] = fmt::format("synthetic flyingthings test split (seeds {}+)", kTestSeedBase);
  for (const auto& [role, v] : by_role) ctx.num_videos[role] = static_cast<int>(v.size());
  ctx.trackers_2d = options.trackers_2d;
  ctx.interps = options.interps;
  ctx.methods_3d = options.methods_3d;
  for (const std::string m : {"tracker-no-motion-prior", "tracker-single-appearance", "tracker-no-smoothness"}) {
    ctx.absent[m] = "ablation checkpoints are trained with lt3d train (see models/README.md), not by reproduce";
  }
  if (tracker_methods.empty()) {
    ctx.absent["tracker"] = tracker_absent;
    ctx.absent["chain-model"] = tracker_absent;
  }
  for (const std::string est : {"nsfp", "fastnsf"}) {
    if (std::find(sceneflow_run.begin(), sceneflow_run.end(), est) == sceneflow_run.end()) {
      ctx.absent[est] = !HasNeuralSceneFlow() ? "this build has no LibTorch" : "not run by default; run lt3d reproduce --sceneflow";
    }
  }
  result.tables = BuildPaperTables(result.summaries, ctx);
  std::string all_md = "# lt3d reproduction of the seed paper's tables\n\n";
  for (const auto& t : result.tables) {
    WriteFileAtomic(out / "tables" / (t.id + ".md"), t.ToMarkdown());
    WriteFileAtomic(out / "tables" / (t.id + ".tex"), t.ToLatex());
    all_md += t.ToMarkdown();
  }
  WriteFileAtomic(out / "tables.md", all_md);
  result.stages.push_back({"tables", true, fmt::format("{} tables in {} (Markdown and LaTeX)", result.tables.size(), (out / "tables").string())});

  // 5. Trajectory renders of the first kubric video, one per method family.
  if (!by_role["kubric"].empty()) {
    const DataEntry& d = by_role["kubric"].front();
    const Sequence seq = ReadSequenceHdf5(d.path);
    std::vector<std::string> render_methods;
    for (const auto& t : options.trackers_2d) render_methods.push_back(t + "+" + options.interps.front());
    for (const auto& m : options.methods_3d) render_methods.push_back(m);
    for (const auto& m : tracker_methods) render_methods.push_back(m);
    for (const auto& m : render_methods) {
      const std::string stem = d.name + "_" + m;
      const fs::path png = out / "renders" / (stem + ".png");
      const fs::path mp4 = out / "renders" / (stem + ".mp4");
      if (options.force || !fs::exists(png) || !fs::exists(mp4)) {
        RenderTrajectories(seq, ReadPredictionHdf5(PredictionPath(out, m, d)), out / "renders", stem);
      }
      result.renders.push_back(fs::path("renders") / (stem + ".png"));
      result.renders.push_back(fs::path("renders") / (stem + ".mp4"));
    }
    result.stages.push_back({"renders", true, fmt::format("{} methods on {} (PNG + MP4) in {}", render_methods.size(),
                                                          d.name, (out / "renders").string())});
  }

  // 6. Report.
  WriteReportHtml(out / "report.html", result);
  result.stages.push_back({"report", true, (out / "report.html").string()});

  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteFileAtomic(out / "results_per_video.csv", per_video_csv);
  WriteFileAtomic(out / "results.json", result.ToJson().dump(2) + "\n");
  WriteFileAtomic(out / "reproduce.json",
                  nlohmann::json{{"stages", result.ToJson()["stages"]}, {"data", result.ToJson()["data"]},
                                 {"seconds", result.seconds}}
                          .dump(2) +
                      "\n");
  return result;
}

}  // namespace lt3d::reports
