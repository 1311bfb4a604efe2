#include "reports/reproduce.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numeric>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "baselines/external2d.h"
#include "baselines/neural_flow.h"
#include "baselines/registry.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/file_lock.h"
#include "core/hdf5_io.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "data_manifest/manifest.h"
#include "lifting/depth_sampling.h"
#include "lifting/lift.h"
#include "loaders/data_spec.h"
#include "loaders/lsfodyssey.h"
#include "loaders/tapvid3d.h"
#include "core/npz.h"
#include "metrics/aggregate.h"
#include "metrics/seed3d.h"
#include "metrics/tapvid3d.h"
#include "reports/evaluate.h"
#include "reports/paper_tables.h"
#include "reports/published.h"
#include "reports/renders.h"
#include "reports/report_html.h"
#include "synth/synth.h"
#ifdef LT3D_HAVE_TRACKER
#include "tracker/tracker.h"
#endif

namespace lt3d::reports {
namespace fs = std::filesystem;

namespace {

// The real datasets reproduce can run on: manifest name -> (role, split).
const std::map<std::string, std::pair<std::string, std::string>>& RealSuites() {
  static const std::map<std::string, std::pair<std::string, std::string>> suites = {
      {"kubric", {"kubric", "validation"}}, {"pointodyssey", {"odyssey", "test"}}};
  return suites;
}

}  // namespace

std::string ReproduceOptions::Validate() const {
  if (out_dir.empty()) return "the output folder must not be empty";
  if (suites.empty()) return "--suite: name at least one of synthetic, kubric, pointodyssey, tapvid3d, lsfodyssey";
  for (size_t i = 0; i < suites.size(); ++i) {
    if (suites[i] != "synthetic" && suites[i] != "tapvid3d" && suites[i] != "lsfodyssey" &&
        RealSuites().count(suites[i]) == 0) {
      return fmt::format("--suite {}: not one of synthetic, kubric, pointodyssey, tapvid3d, lsfodyssey (the datasets that fill the "
                         "tables; score others with lt3d eval)", suites[i]);
    }
    if (std::find(suites.begin(), suites.begin() + i, suites[i]) != suites.begin() + i) {
      return fmt::format("--suite {} given twice", suites[i]);
    }
  }
  if (tapvid3d_split != "minival" && tapvid3d_split != "full_eval") {
    return fmt::format("--tapvid3d-split {}: expected minival or full_eval", tapvid3d_split);
  }
  if (!depth_dir.empty()) {
    std::error_code error;
    if (!fs::is_directory(depth_dir, error)) return fmt::format("--depth {}: not a folder", depth_dir.string());
  }
  try {
    if (metrics::ParseTapvid3dScaling(tapvid3d_scaling) == metrics::Tapvid3dScaling::kLocalNeighborhood) {
      return "--tapvid3d-scaling local_neighborhood is trackwise only; pick a per-video scaling";
    }
  } catch (const InvalidArgument& e) {
    return fmt::format("--tapvid3d-scaling: {}", e.what());
  }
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
  // External names (2D, then 3D) and folders; a 3D name is a method id itself, so it must not be
  // one of the built-in or tracker methods either.
  std::set<std::string> names_seen;
  auto check_external = [&](const std::string& name, const fs::path& dir, bool is_3d) -> std::string {
    const char* option = is_3d ? "external-3d" : "external";
    const bool plain = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
    });
    if (!plain) return fmt::format("{} name '{}': use lower-case letters, digits, '-' and '_'", option, name);
    const auto known = Baselines();
    const bool builtin = std::any_of(known.begin(), known.end(), [&](const BaselineInfo& b) { return b.name == name; });
    bool tracker_method = name == "tracker" || name == "tracker-stage1";
    for (const auto& a : TrackerAblations()) tracker_method = tracker_method || a.method == name;
    if (builtin || tracker_method || std::find(trackers_2d.begin(), trackers_2d.end(), name) != trackers_2d.end()) {
      return fmt::format("{} name '{}' is the name of a built-in method", option, name);
    }
    if (!names_seen.insert(name).second) return fmt::format("external name '{}' given twice", name);
    std::error_code error;
    if (!fs::is_directory(dir, error)) return fmt::format("{} {}: {} is not a folder", option, name, dir.string());
    return "";
  };
  for (const auto& e : external) {
    const std::string bad = check_external(e.name, e.dir, false);
    if (!bad.empty()) return bad;
  }
  for (const auto& e : external_3d) {
    const std::string bad = check_external(e.name, e.dir, true);
    if (!bad.empty()) return bad;
  }
  if (bootstrap_resamples < 0) return "bootstrap resamples must be >= 0";
  for (const auto& e : sceneflow_estimators) {
    if (e != "nsfp" && e != "fastnsf") return fmt::format("unknown scene-flow estimator '{}' (nsfp, fastnsf)", e);
  }
  if (sceneflow_iterations <= 0) return "scene-flow iterations must be positive";
  return EffectiveSuite().Validate();
}

namespace {

// "NAME=DIR" or "NAME=DIR:SUFFIX" with SUFFIX one of `suffixes` (else a colon belongs to the
// folder's path): name, folder and the suffix found (empty when none).
struct NameDirSuffix {
  std::string name, dir, suffix;
};
NameDirSuffix SplitExternal(const std::string& text, const std::string& option, const std::vector<std::string>& suffixes,
                            const std::string& form) {
  const auto eq = text.find('=');
  LT3D_CHECK_INPUT(eq != std::string::npos && eq > 0 && eq + 1 < text.size(), InvalidArgument,
                   "--{} '{}': expected {}", option, text, form);
  NameDirSuffix out{text.substr(0, eq), text.substr(eq + 1), ""};
  const auto colon = out.dir.rfind(':');
  if (colon != std::string::npos &&
      std::find(suffixes.begin(), suffixes.end(), out.dir.substr(colon + 1)) != suffixes.end()) {
    out.suffix = out.dir.substr(colon + 1);
    out.dir = out.dir.substr(0, colon);
  }
  return out;
}

}  // namespace

ExternalPredictions ExternalPredictions::Parse(const std::string& text) {
  std::vector<std::string> suffixes;
  for (CoordConvention c : {CoordConvention::kPixel, CoordConvention::kRaster, CoordConvention::kNormalized}) {
    suffixes.push_back(CoordConventionName(c));
  }
  const NameDirSuffix parts = SplitExternal(text, "external", suffixes, "NAME=DIR or NAME=DIR:COORDS (COORDS pixel, raster or normalized)");
  ExternalPredictions e;
  e.name = parts.name;
  e.dir = parts.dir;
  if (!parts.suffix.empty()) e.coords = ParseCoordConvention(parts.suffix);
  return e;
}

External3dPredictions External3dPredictions::Parse(const std::string& text) {
  const NameDirSuffix parts = SplitExternal(text, "external-3d", {"camera", "world"}, "NAME=DIR, NAME=DIR:camera or NAME=DIR:world");
  External3dPredictions e;
  e.name = parts.name;
  e.dir = parts.dir;
  if (!parts.suffix.empty()) e.frame = ParsePointFrame(parts.suffix);
  return e;
}

const std::vector<std::string>& External3dPeers() {
  static const std::vector<std::string> peers = {"spatialtracker", "delta", "tapip3d", "scenetracker", "cotracker3"};
  return peers;
}

const std::vector<TrackerAblation>& TrackerAblations() {
  static const std::vector<TrackerAblation> list = {
      {"tracker-no-motion-prior", "no-motion-prior", "--no-motion-prior"},
      {"tracker-single-appearance", "single-appearance", "--single-appearance"},
      {"tracker-no-smoothness", "no-smoothness", "--no-smooth"},
      {"tracker-no-static-gate", "no-static-gate", "--no-static-gate"}};
  return list;
}

namespace {

constexpr const char* kTrackerNoFlowCue = "tracker-no-flow-cue";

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

// A test video as the main job's methods and the tracker read it: their rgb and depth (and the
// cameras and GT), without decoding the masks and normals that none of them reads (of a
// PointOdyssey-like frame, 60% of the bytes to inflate).
Sequence ReadVideo(const fs::path& path) {
  SequenceReadOptions ro;
  ro.mask = false;
  ro.normals = false;
  return ReadSequenceHdf5(path, ro);
}

// Runs one 2D tracker on one video and lifts it with every interpolation (one 2D run, several
// liftings). Returns the number of prediction files written.
int Run2dTracker(const std::string& tracker, const DataEntry& d, const ReproduceOptions& o,
                 const BaselineOptions& base = BaselineOptions{}, const std::string& baseline = "") {
  std::vector<std::string> todo;
  for (const auto& in : o.interps) {
    if (o.force || !fs::exists(PredictionPath(o.out_dir, tracker + "+" + in, d))) todo.push_back(in);
  }
  if (todo.empty()) return 0;
  const Sequence seq = ReadVideo(d.path);
  BaselineOptions bo = base;
  bo.lift.sampling.interp = ParseInterp(todo.front());
  const BaselineResult first = RunBaseline(baseline.empty() ? tracker : baseline, seq, bo);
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
  const Sequence seq = ReadVideo(d.path);
  BaselineResult r = RunBaseline(method, seq, BaselineOptions{});
  r.prediction.method = method;
  Hdf5WriteOptions wo;
  wo.query_mode = seq.query_mode;
  WritePredictionHdf5(path, r.prediction, d.name, wo);
  return 1;
}

// One external 3D prediction read against its video: the prediction with the GT's queries, and
// how many points are NaN where the GT is visible (allowed: they score as misses). IoError /
// FormatError naming the file when it does not match the video.
struct External3dRead {
  Prediction prediction;
  QueryMode query_mode = QueryMode::kFirst;  // the video's
  long nan_where_visible = 0;
};
External3dRead ReadExternal3d(const fs::path& file, const DataEntry& d, PointFrame frame) {
  const Sequence seq = ReadVideo(d.path);
  PredictionReadOptions ro;
  ro.width = seq.width;
  ro.height = seq.height;
  ro.cameras = seq.cameras;
  ro.xyz_frame = frame;
  PredictionLayout layout = PredictionLayout::kHdf5;
  External3dRead r;
  r.prediction = ReadPredictionFile(file, *seq.gt, ro, &layout);
  r.query_mode = seq.query_mode;
  LT3D_CHECK_INPUT(LayoutHasXyz(layout), FormatError,
                   "{}: a {} file holds 2D tracks only (expected tracks_XYZ (T,N,3) = ({}, {}, 3) and visibility (T,N), "
                   "or an lt3d .h5; give 2D predictions with --external)",
                   file.string(), PredictionLayoutName(layout), d.num_frames, d.num_tracks);
  const TrackSet& gt = *seq.gt;
  for (int i = 0; i < gt.num_tracks; ++i) {
    for (int t = 0; t < gt.num_frames; ++t) {
      if (gt.Valid(i, t) && !gt.Occluded(i, t) && !r.prediction.tracks.Xyz(i, t).allFinite()) ++r.nan_where_visible;
    }
  }
  return r;
}

// Frames of `base` with the depth of `depth` ((T,H,W) metres) in place of their own.
class FramesWithDepth : public FrameSource {
 public:
  FramesWithDepth(std::shared_ptr<const FrameSource> base, std::vector<float> depth, int height, int width)
      : base_(std::move(base)), depth_(std::move(depth)), height_(height), width_(width) {}
  int NumFrames() const override { return base_->NumFrames(); }
  FrameData Load(int t) const override {
    FrameData frame = base_->Load(t);
    frame.depth = cv::Mat(height_, width_, CV_32FC1,
                          const_cast<float*>(depth_.data()) + static_cast<size_t>(t) * height_ * width_)
                      .clone();
    return frame;
  }

 private:
  std::shared_ptr<const FrameSource> base_;
  std::vector<float> depth_;
  int height_, width_;
};

// True (with d's counts filled in and d marked cached) when d.path holds a complete conversion
// from an earlier run and the run does not --force.
bool ReuseConverted(DataEntry& d, const ReproduceOptions& o) {
  if (o.force || !fs::exists(d.path) || !IsLt3dHdf5(d.path)) return false;
  const TrackSet gt = ReadTrackSetHdf5(d.path);
  d.num_frames = gt.num_frames;
  d.num_tracks = gt.num_tracks;
  d.cached = true;
  return true;
}

// The TAPVid-3D videos of the split, converted once to canonical HDF5 (with the given depth when
// there is one) under DIR/data/real/tapvid3d/<split>[-depth]/<source>/<video>.h5.
std::vector<DataEntry> TapVid3dData(const ReproduceOptions& o, const fs::path& data_root) {
  const fs::path root = data_root / data_manifest::FindManifest("tapvid3d").root / o.tapvid3d_split;
  std::error_code error;
  LT3D_CHECK_INPUT(fs::is_directory(root, error), IoError,
                   "reproduce --suite tapvid3d: {} not found (expected {}/{{adt,drivetrack,pstudio}}/<video>.npz under "
                   "the data root, as lt3d data list describes)", root.string(), o.tapvid3d_split);
  const std::vector<fs::path> files = FindTapVid3dFiles(root);
  LT3D_CHECK_INPUT(!files.empty(), IoError, "reproduce --suite tapvid3d: no .npz video under {}", root.string());
  const fs::path out = o.out_dir / "data" / "real" / "tapvid3d" / (o.tapvid3d_split + (o.depth_dir.empty() ? "" : "-depth"));
  std::vector<DataEntry> entries;
  for (const auto& file : files) {
    DataEntry d;
    d.role = "tapvid3d";
    d.name = TapVid3dSequenceName(file);
    d.path = out / (d.name + ".h5");
    if (ReuseConverted(d, o)) {
      entries.push_back(d);
      continue;
    }
    Sequence seq = LoadTapVid3dSequence(file);
    if (!o.depth_dir.empty()) {
      fs::path depth_file = o.depth_dir / (d.name + ".npy");
      if (!fs::is_regular_file(depth_file, error)) depth_file = o.depth_dir / (d.name + ".npz");
      LT3D_CHECK_INPUT(fs::is_regular_file(depth_file, error), IoError,
                       "--depth {}: no {}.npy (nor .npz) for TAPVid-3D video {}", o.depth_dir.string(), d.name, d.name);
      const std::vector<int64_t> shape = {seq.NumFrames(), seq.height, seq.width};
      const NpyArray depth = depth_file.extension() == ".npy" ? ReadNpy(depth_file) : NpzReader(depth_file).Read("depth");
      LT3D_CHECK_INPUT(depth.shape.size() == 3 && static_cast<int64_t>(depth.shape[0]) == shape[0] &&
                           static_cast<int64_t>(depth.shape[1]) == shape[1] && static_cast<int64_t>(depth.shape[2]) == shape[2],
                       FormatError, "{}: depth of shape {} (expected (T,H,W) = ({}, {}, {}) metres, as the video)",
                       depth_file.string(), depth.DescribeShape(), shape[0], shape[1], shape[2]);
      seq.frames = std::make_shared<FramesWithDepth>(seq.frames, depth.ToFloat(), seq.height, seq.width);
    }
    WriteSequenceHdf5(d.path, seq);
    d.num_frames = seq.NumFrames();
    d.num_tracks = seq.gt ? seq.gt->num_tracks : 0;
    entries.push_back(d);
  }
  return entries;
}

// The LSFOdyssey test videos under <data root>/lsfodyssey/test (one folder per video holding the
// manifest's files, directly or one level down), converted once to canonical HDF5 under
// DIR/data/real/lsfodyssey/test/<video>.h5 and named "test/<video>" (the path below test/).
// Every video folder (one holding track.npz) is checked before any conversion: one lacking
// another file fails naming it.
std::vector<DataEntry> LsfOdysseyData(const ReproduceOptions& o, const fs::path& data_root) {
  const data_manifest::Manifest& manifest = data_manifest::FindManifest("lsfodyssey");
  const fs::path root = data_root / manifest.root / "test";
  const std::string files = fmt::format("{}", fmt::join(manifest.entry.required, ", "));
  std::error_code error;
  LT3D_CHECK_INPUT(fs::is_directory(root, error), IoError,
                   "reproduce --suite lsfodyssey: {} not found (expected test/<video>/ holding {} under the data root, "
                   "as lt3d data list describes)", root.string(), files);
  // The folders holding track.npz, directly under test/ or one level down.
  const std::vector<fs::path> videos = FindLsfOdysseySequences(root);
  LT3D_CHECK_INPUT(!videos.empty(), IoError,
                   "reproduce --suite lsfodyssey: no video under {} (expected folders holding {})", root.string(), files);
  for (const auto& dir : videos) {
    std::vector<std::string> missing;
    for (const auto& f : manifest.entry.required) {
      if (!fs::is_regular_file(dir / f, error)) missing.push_back(f);
    }
    LT3D_CHECK_INPUT(missing.empty(), IoError, "reproduce --suite lsfodyssey: {} lacks {} (an LSFOdyssey video holds {})",
                     dir.string(), fmt::join(missing, ", "), files);
  }
  const fs::path out = o.out_dir / "data" / "real" / "lsfodyssey";
  std::vector<DataEntry> entries;
  for (const auto& dir : videos) {
    DataEntry d;
    d.role = "lsfodyssey";
    d.name = "test/" + dir.lexically_relative(root).generic_string();
    d.path = out / (d.name + ".h5");
    if (!ReuseConverted(d, o)) {
      Sequence seq = LoadLsfOdysseySequence(dir);
      seq.name = d.name;
      WriteSequenceHdf5(d.path, seq);
      d.num_frames = seq.NumFrames();
      d.num_tracks = seq.gt ? seq.gt->num_tracks : 0;
    }
    entries.push_back(d);
  }
  return entries;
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

struct TrackerJob {
  std::string method;
  fs::path checkpoint;
  bool chain = false;
  DataEntry data;
  bool flow_cue = true;  // tracker::TrackOptions::flow_cue
};

fs::path StatsPath(const fs::path& out, const std::string& method, const DataEntry& d) {
  return out / "stats" / method / d.role / (d.name + ".json");
}

// One (method, video) of the tracker with its own Tracker and LibTorch on the calling thread only,
// so jobs run side by side with the bits of a 1-thread run; `seq` is the video, `cache` the
// encodings of its frames shared by the video's methods. The stats file is written first and the
// prediction last: a prediction that exists marks a complete job (RunTrackerVideo skips those).
void RunTrackerJob(const TrackerJob& job, const Sequence& seq, tracker::FrameCache& cache, const ReproduceOptions& o) {
  const fs::path path = PredictionPath(o.out_dir, job.method, job.data);
  const fs::path stats_path = StatsPath(o.out_dir, job.method, job.data);
  tracker::TrackOptions to;
  to.checkpoint = job.checkpoint;
  to.chain = job.chain;
  to.flow_cue = job.flow_cue;
  to.threads = 1;
  tracker::Tracker tr(to);
  tracker::TrackStats stats;
  Prediction pred = tr.Track(seq, &stats, &cache);
  pred.method = job.method;
  const nlohmann::json j = {{"checkpoint", job.checkpoint.string()},
                            {"frames", stats.frames},
                            {"seconds", stats.seconds},
                            {"frames_encoded", stats.frames_encoded},
                            {"frames_reused", stats.frames_reused},
                            {"flow_cue", job.flow_cue},
                            {"query_steps_gate_moving", stats.steps_moving},
                            {"query_steps_flow_cue", stats.steps_flow_cue},
                            {"query_steps_cue_neighbours", stats.steps_cue_neighbours},
                            {"query_steps_cue_still", stats.steps_cue_still},
                            {"query_steps_cue_unseen_held", stats.steps_cue_held},
                            {"query_steps_refound", stats.steps_refound},
                            {"query_steps_move_deferred", stats.steps_move_deferred},
                            {"compression_ratio_per_level", stats.compression_ratio}};
  WriteFileAtomic(stats_path, j.dump(2) + "\n");
  Hdf5WriteOptions wo;
  wo.query_mode = seq.query_mode;
  WritePredictionHdf5(path, pred, job.data.name, wo);
}

// The tracker's methods on one video in turn (`jobs` share its data entry), reading the video once
// and encoding each frame once per backbone: the shipped model, its ablations and its stage-1
// chaining share stage 1's frozen backbone (tracker::FrameCache; the same bits as encoding anew).
int RunTrackerVideo(const std::vector<TrackerJob>& jobs, const ReproduceOptions& o) {
  int written = 0;
  std::optional<Sequence> seq;
  tracker::FrameCache cache;
  for (const auto& job : jobs) {
    if (!o.force && fs::exists(PredictionPath(o.out_dir, job.method, job.data)) &&
        fs::exists(StatsPath(o.out_dir, job.method, job.data))) {
      continue;
    }
    if (!seq) seq = ReadVideo(job.data.path);
    RunTrackerJob(job, *seq, cache, o);
    ++written;
  }
  return written;
}

// The stage-1 network's flow for every pair of one flyingthings file (method "tracker-stage1").
int RunTrackerSceneFlow(const fs::path& checkpoint, const DataEntry& d, const ReproduceOptions& o) {
  const fs::path path = PredictionPath(o.out_dir, "tracker-stage1", d);
  if (!o.force && fs::exists(path)) return 0;
  tracker::TrackOptions to;
  to.checkpoint = checkpoint;
  to.chain = true;
  to.threads = 1;
  tracker::Tracker tr(to);
  std::vector<SceneFlowPair> pairs = ReadSceneFlowPairsHdf5(d.path);
  for (auto& pair : pairs) pair.flow = tr.SceneFlow(pair);
  WriteSceneFlowPairsHdf5(path, pairs);
  return 1;
}
#endif

// Fits a neural scene-flow estimator to every pair of one flyingthings file and writes the pairs
// with the estimated flow (a scene-flow HDF5 that Evaluate scores against the GT pairs).
int RunSceneFlowEstimator(const std::string& name, const DataEntry& d, const ReproduceOptions& o) {
  const fs::path path = PredictionPath(o.out_dir, name, d);
  if (!o.force && fs::exists(path)) return 0;
  std::vector<SceneFlowPair> pairs = ReadSceneFlowPairsHdf5(d.path);
  NeuralFlowOptions no = DefaultNeuralFlowOptions(name);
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
      values["delta_avg_moving_" + w] = r.delta_avg_by_motion[metrics::kMoving];
      values["delta_avg_static_" + w] = r.delta_avg_by_motion[metrics::kStatic];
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
    const Sequence seq = ReadVideo(d.path);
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

namespace {

const std::vector<std::string> kTrackRoles = {"kubric", "odyssey", "tapvid3d", "lsfodyssey"};
// TAPVid-3D ships no depth: without --depth only the methods that need none run there.
bool NeedsDepth(const std::string& method) { return method != "static"; }

struct ExternalRun {
  const ExternalPredictions* spec;
  std::map<std::string, fs::path> file_of;  // video name -> its file
};
struct External3dRun {
  const External3dPredictions* spec;
  std::map<std::string, fs::path> file_of;
  long nan_where_visible = 0;
};

// What the stages share: the data, the methods and where each runs (made by MakePlan, the same
// in a whole run, every shard and the merge).
struct Plan {
  ReproduceResult result;  // the data and the data stages, then the rest
  std::map<std::string, std::vector<DataEntry>> by_role;
  std::map<std::string, std::string> real_description;  // role -> the tables' data line
  bool tapvid3d_has_depth = false;
  std::vector<ExternalRun> externals;
  std::vector<External3dRun> externals_3d;
  std::map<std::string, std::set<std::string>> restricted_roles;  // method -> the roles it has
  std::vector<std::string> methods;  // every method scored, the tracker's last
  std::vector<std::string> tracker_methods;
  std::string tracker_absent, tracker_checkpoint;
  std::map<std::string, std::string> ablation_absent;
  fs::path stage1_checkpoint;
#ifdef LT3D_HAVE_TRACKER
  std::vector<TrackerJob> tracker_jobs;
#endif

  bool IsTracker(const std::string& method) const {
    return std::find(tracker_methods.begin(), tracker_methods.end(), method) != tracker_methods.end();
  }
  bool IsExternal3d(const std::string& method) const {
    return std::any_of(externals_3d.begin(), externals_3d.end(), [&](const External3dRun& e) { return e.spec->name == method; });
  }
  // Which roles a method has predictions for.
  bool RunsOn(const std::string& method, const std::string& role) const {
    if (role == "tapvid3d") {
      if (IsTracker(method)) return false;
      if (!tapvid3d_has_depth && !IsExternal3d(method) && NeedsDepth(method)) return false;
    }
    auto restricted = restricted_roles.find(method);
    if (restricted != restricted_roles.end()) return restricted->second.count(role) > 0;
    return !IsTracker(method) || role == "kubric" || method == "tracker" || method == "chain-model";
  }
};

// Whether the run shares its output folder with other processes (shards, a merge): then every
// piece of shared work (a data file, a conversion, the retrained model, a job) is made under a
// lock in DIR/locks (core/file_lock.h), and --force applies to the shard's own jobs only.
struct Sharing {
  bool shared = false;
  ShardSpec shard;  // count 0 in a merge
};

fs::path LockPath(const fs::path& out, const std::string& what) { return out / "locks" / (what + ".lock"); }

// fn() under the lock in a shared run (waiting while another process holds it), plainly otherwise.
void WithSharedLock(const Sharing& sharing, const fs::path& lock, const std::function<void()>& fn) {
  if (!sharing.shared) return fn();
  MakeOnce(lock, [] { return false; }, fn);
}

// The synthetic files among concurrent shards: each starts at its own offset in the suite and
// first makes the files that no other process is making, then waits for (or makes) the rest.
void MakeSharedData(const std::vector<SuiteEntry>& suite, const fs::path& out, const ShardSpec& shard) {
  const size_t n = suite.size();
  if (n == 0) return;
  auto path_of = [&](const SuiteEntry& e) { return out / "data" / e.role / (e.options.SequenceName() + ".h5"); };
  auto lock_of = [&](const SuiteEntry& e) { return LockPath(out, "data/" + e.role + "/" + e.options.SequenceName()); };
  auto done = [&](const SuiteEntry& e) { return fs::exists(path_of(e)) && IsLt3dHdf5(path_of(e)); };
  const size_t offset = shard.count > 0 ? n * static_cast<size_t>(shard.index) / static_cast<size_t>(shard.count) : 0;
  for (size_t k = 0; k < n; ++k) {
    const SuiteEntry& e = suite[(offset + k) % n];
    if (done(e)) continue;
    if (auto lock = FileLock::TryAcquire(lock_of(e))) {
      if (!done(e)) MakeData(e, out / "data", true);
    }
  }
  for (const auto& e : suite) {
    MakeOnce(lock_of(e), [&] { return done(e); }, [&] { MakeData(e, out / "data", true); });
  }
}

// The data, the methods and the tracker's jobs (after retraining, with --retrain).
Plan MakePlan(const ReproduceOptions& options, const Sharing& sharing) {
  Plan plan;
  ReproduceResult& result = plan.result;
  const fs::path& out = options.out_dir;
  // Shared work is never forced: the shards would remake each other's files.
  ReproduceOptions unforced = options;
  unforced.force = false;
  const ReproduceOptions& data_options = sharing.shared ? unforced : options;

  // 1. Data: the synthetic suite less the roles real datasets take, then the real datasets.
  std::map<std::string, std::string> real_of_role;  // role -> real dataset
  for (const auto& name : options.suites) {
    if (RealSuites().count(name)) real_of_role[RealSuites().at(name).first] = name;
  }
  std::vector<SuiteEntry> suite;
  if (std::find(options.suites.begin(), options.suites.end(), "synthetic") != options.suites.end()) {
    for (auto& entry : SyntheticTestSuite(options.EffectiveSuite())) {
      if (real_of_role.count(entry.role) == 0) suite.push_back(std::move(entry));
    }
  }
  {
    Progress progress("synthetic data", static_cast<long>(suite.size()));
    if (sharing.shared) MakeSharedData(suite, out, sharing.shard);
    for (const auto& entry : suite) {
      result.data.push_back(MakeData(entry, out / "data", data_options.force));
      progress.Tick();
    }
  }
  result.stages.push_back({"synthetic data", !suite.empty(), fmt::format("{} test files under {}", suite.size(), (out / "data").string())});
  std::map<std::string, std::string>& real_description = plan.real_description;  // role -> the tables' data line
  const fs::path data_root = DataRoot(options.data_root);
  for (const auto& [role, name] : real_of_role) {
    const data_manifest::Manifest& manifest = data_manifest::FindManifest(name);
    const std::string split = RealSuites().at(name).second;
    const data_manifest::DatasetStatus status = data_manifest::CheckDataset(manifest, data_root);
    LT3D_CHECK_INPUT(status.present, IoError, "reproduce --suite {}: not found under the data root {} (expected {})", name,
                     data_root.string(), (data_root / manifest.root).string());
    data_manifest::ConvertOptions co;
    co.out_dir = out / "data" / "real" / name;
    co.show_progress = !IsQuiet();
    data_manifest::ConvertResult converted;
    WithSharedLock(sharing, LockPath(out, "real/" + name),
                   [&] { converted = data_manifest::ConvertDataset(manifest, data_root, co); });
    std::vector<fs::path> files;
    for (const auto& path : converted.outputs) {
      if (path.parent_path().filename() == split) files.push_back(path);
    }
    std::sort(files.begin(), files.end());
    LT3D_CHECK_INPUT(!files.empty(), IoError, "reproduce --suite {}: no video of its {} split under {}", name, split,
                     (data_root / manifest.root).string());
    for (const auto& path : files) {
      DataEntry d;
      d.role = role;
      d.name = ReadHdf5Header(path).name;  // "<split>/<video>": the name lt3d eval matches predictions by
      d.path = path;
      const TrackSet gt = ReadTrackSetHdf5(path);
      d.num_frames = gt.num_frames;
      d.num_tracks = gt.num_tracks;
      d.cached = converted.converted == 0;
      result.data.push_back(d);
    }
    real_description[role] = fmt::format("real {} ({} split under {})", name, split, (data_root / manifest.root).string());
    result.stages.push_back({"real data", true, fmt::format("{}: {} {} videos as the {} role ({} converted now)", name,
                                                            files.size(), split, role, converted.converted)});
  }
  if (std::find(options.suites.begin(), options.suites.end(), "tapvid3d") != options.suites.end()) {
    std::vector<DataEntry> videos;
    WithSharedLock(sharing, LockPath(out, "real/tapvid3d"), [&] { videos = TapVid3dData(data_options, data_root); });
    result.data.insert(result.data.end(), videos.begin(), videos.end());
    real_description["tapvid3d"] = fmt::format("real TAPVid-3D {} ({} videos under {}{})", options.tapvid3d_split,
                                               videos.size(), (data_root / "tapvid3d" / options.tapvid3d_split).string(),
                                               options.depth_dir.empty() ? ", no depth" : ", depth from " + options.depth_dir.string());
    result.stages.push_back({"real data", true, fmt::format("tapvid3d: {} {} videos as the tapvid3d role{}", videos.size(),
                                                            options.tapvid3d_split,
                                                            options.depth_dir.empty() ? "" : " with the given depth")});
  }
  if (std::find(options.suites.begin(), options.suites.end(), "lsfodyssey") != options.suites.end()) {
    std::vector<DataEntry> videos;
    WithSharedLock(sharing, LockPath(out, "real/lsfodyssey"), [&] { videos = LsfOdysseyData(data_options, data_root); });
    const int converted = static_cast<int>(std::count_if(videos.begin(), videos.end(), [](const DataEntry& d) { return !d.cached; }));
    result.data.insert(result.data.end(), videos.begin(), videos.end());
    const fs::path root = data_root / data_manifest::FindManifest("lsfodyssey").root / "test";
    real_description["lsfodyssey"] = fmt::format("real LSFOdyssey test split under {}", root.string());
    result.stages.push_back({"real data", true, fmt::format("lsfodyssey: {} test videos as the lsfodyssey role ({} converted now)",
                                                            videos.size(), converted)});
  }
  auto& by_role = plan.by_role;
  for (const auto& d : result.data) by_role[d.role].push_back(d);
  const std::vector<std::string>& track_roles = kTrackRoles;
  plan.tapvid3d_has_depth = !options.depth_dir.empty();
  // External 2D and 3D predictions, matched to the videos before any method runs: per role, a
  // file for every video or for none.
  std::map<std::string, std::vector<std::string>> names_by_role;
  for (const auto& d : result.data) names_by_role[d.role].push_back(d.name);
  struct ExternalFiles {
    std::map<std::string, fs::path> file_of;  // video name -> its file
    std::set<std::string> roles;              // the roles it has files for
  };
  auto match_external = [&](const std::string& option, const std::string& name, const fs::path& dir) {
    ExternalFiles files;
    std::string example;
    for (const auto& role : track_roles) {
      std::vector<std::string> missing;
      const std::vector<std::string>& names = names_by_role[role];
      for (const auto& video : names) {
        if (example.empty()) example = video;
        fs::path file;
        for (const char* ext : {".npz", ".h5"}) {
          if (fs::is_regular_file(dir / (video + ext))) {
            file = dir / (video + ext);
            break;
          }
        }
        if (file.empty()) {
          missing.push_back(video);
        } else {
          files.file_of[video] = file;
        }
      }
      if (missing.size() == names.size()) continue;
      LT3D_CHECK_INPUT(missing.empty(), InvalidArgument,
                       "{} {}: {} has files for {} of the {} {} videos ({}.npz or .h5 is missing)", option, name,
                       dir.string(), names.size() - missing.size(), names.size(), role, missing.front());
      files.roles.insert(role);
    }
    LT3D_CHECK_INPUT(!files.roles.empty(), InvalidArgument,
                     "{} {}: {} holds no file of this suite's videos (expected <video>.npz or <video>.h5, e.g. {}.npz)",
                     option, name, dir.string(), example);
    return files;
  };
  auto& externals = plan.externals;
  auto& restricted_roles = plan.restricted_roles;
  for (const auto& e : options.external) {
    ExternalFiles files = match_external("external", e.name, e.dir);
    for (const auto& in : options.interps) restricted_roles[e.name + "+" + in] = files.roles;
    externals.push_back({&e, std::move(files.file_of)});
  }
  // External 3D predictions are read in full now, so that a file of the wrong shape fails before
  // any method runs; they are converted to canonical predictions in the methods stage.
  auto& externals_3d = plan.externals_3d;
  for (const auto& e : options.external_3d) {
    ExternalFiles files = match_external("external-3d", e.name, e.dir);
    External3dRun run{&e, std::move(files.file_of), 0};
    for (const auto& d : result.data) {
      auto file = run.file_of.find(d.name);
      if (file != run.file_of.end() && files.roles.count(d.role)) {
        run.nan_where_visible += ReadExternal3d(file->second, d, e.frame).nan_where_visible;
      }
    }
    restricted_roles[e.name] = files.roles;
    externals_3d.push_back(std::move(run));
  }

  // 2. Methods.
  auto& methods = plan.methods;
  for (const auto& t : options.trackers_2d) {
    for (const auto& in : options.interps) methods.push_back(t + "+" + in);
  }
  for (const auto& m : options.methods_3d) methods.push_back(m);
  for (const auto& e : externals) {
    for (const auto& in : options.interps) methods.push_back(e.spec->name + "+" + in);
  }
  for (const auto& e : externals_3d) methods.push_back(e.spec->name);
  // The tracker's methods, or why they do not run. kubric: every tracker method; odyssey and
  // lsfodyssey: the tracker and its stage-1 chaining (not the ablations).
  auto& tracker_methods = plan.tracker_methods;
  std::string& tracker_absent = plan.tracker_absent;
  auto& ablation_absent = plan.ablation_absent;
#ifdef LT3D_HAVE_TRACKER
  std::string& tracker_checkpoint = plan.tracker_checkpoint;
  fs::path& stage1_checkpoint = plan.stage1_checkpoint;
  auto& tracker_jobs = plan.tracker_jobs;
  if (!options.EffectiveRunTracker()) {
    tracker_absent = options.quick ? "--quick runs no LibTorch method (its golden results must not depend on LibTorch's CPU kernels)"
                                   : "not run (--no-tracker)";
  } else {
    if (options.retrain) WithSharedLock(sharing, LockPath(out, "model"), [&] { Retrain(data_options); });
    const fs::path checkpoint = TrackerCheckpoint(options);
    stage1_checkpoint = checkpoint.parent_path() / "sceneflow.pt";
    if (!fs::exists(checkpoint) || !fs::exists(stage1_checkpoint)) {
      tracker_absent = fmt::format("no checkpoint at {} (with sceneflow.pt beside it); train one: lt3d reproduce --retrain",
                                   checkpoint.string());
    } else {
      tracker_checkpoint = checkpoint.string();
      // tracker-no-flow-cue: the shipped weights without the 2D-flow cue (an inference switch;
      // tracker/flow_cue.h), the ablation of lt3d's addition.
      tracker_methods = {"chain-model", "tracker", kTrackerNoFlowCue};
      plan.restricted_roles[kTrackerNoFlowCue] = {"kubric", "lsfodyssey"};
      std::map<std::string, fs::path> checkpoints = {
          {"chain-model", stage1_checkpoint}, {"tracker", checkpoint}, {kTrackerNoFlowCue, checkpoint}};
      const fs::path ablations = options.ablations_dir.empty() ? checkpoint.parent_path() / "ablations" : options.ablations_dir;
      for (const auto& a : TrackerAblations()) {
        const fs::path ck = ablations / a.folder / "track.pt";
        if (fs::exists(ck)) {
          tracker_methods.push_back(a.method);
          checkpoints[a.method] = ck;
        } else {
          ablation_absent[a.method] = fmt::format("no ablation checkpoint at {} (lt3d train --stage track --init {} --out {} {})",
                                                  ck.string(), stage1_checkpoint.string(), (ablations / a.folder).string(),
                                                  a.train_switch);
        }
      }
      // The long videos first, so that they do not end up last on one core: the tracker and its
      // stage-1 chaining (the reference every long-video table needs beside holding still).
      for (const std::string role : {"odyssey", "lsfodyssey"}) {
        for (const auto& d : by_role[role]) {
          tracker_jobs.push_back({"tracker", checkpoint, false, d});
          tracker_jobs.push_back({"chain-model", stage1_checkpoint, true, d});
          if (role == "lsfodyssey") tracker_jobs.push_back({kTrackerNoFlowCue, checkpoint, false, d, false});
        }
      }
      // The paper's stage-2 ablations run as the network alone, without the 2D-flow cue: the paper
      // has no cue, and with it the network's motion decides only the steps the cue proposes
      // nothing for (models/cpu/README.md); they compare with tracker-no-flow-cue, the same
      // inference on the full model's weights.
      auto with_cue = [&](const std::string& m) {
        if (m == kTrackerNoFlowCue) return false;
        return std::none_of(TrackerAblations().begin(), TrackerAblations().end(),
                            [&](const TrackerAblation& a) { return a.method == m; });
      };
      for (const auto& d : by_role["kubric"]) {
        for (const auto& m : tracker_methods) tracker_jobs.push_back({m, checkpoints[m], m == "chain-model", d, with_cue(m)});
      }
    }
  }
#else
  tracker_absent = "this build has no LibTorch (configured with -DLT3D_WITH_TORCH=OFF)";
#endif
  if (tracker_methods.empty()) {
    for (const auto& a : TrackerAblations()) ablation_absent[a.method] = tracker_absent;
  }
  for (const auto& m : tracker_methods) methods.push_back(m);
  return plan;
}

// One job to run: what it is, and the call that makes its outputs (the number of files written).
struct JobRun {
  ReproduceJob job;
  // How its group runs: 0 the methods and 1 the external 3D conversions in order, 2 the tracker and
  // 3 its stage 1 on the pairs one job per core, 4 the neural scene-flow fits in order.
  int group = 0;
  std::function<int()> run;
};

// Rough cost of a job: frames x points x a weight per kind of method. Only the balance between
// shards depends on it; the weights order the kinds (the tracker's network far above a 2D tracker,
// a 2D tracker above lifting or holding points still), they are not measured seconds.
double FramePoints(const DataEntry& d) { return std::max(d.num_frames, 1) * static_cast<double>(std::max(d.num_tracks, 1)); }
// A scene-flow file (num_tracks = its pairs) counts 2 frames of 8,192 points a pair.
double PairPoints(const DataEntry& d) { return std::max(d.num_tracks, 1) * 2.0 * 8192; }

std::vector<JobRun> PlanJobs(const Plan& plan, const ReproduceOptions& o) {
  std::vector<JobRun> jobs;
  auto add = [&](int group, const std::string& method, const DataEntry& d, double cost, std::vector<fs::path> outputs,
                 std::function<int()> run) {
    ReproduceJob job;
    job.method = method;
    job.role = d.role;
    job.video = d.name;
    job.cost = cost;
    job.outputs = std::move(outputs);
    jobs.push_back({std::move(job), group, std::move(run)});
  };
  auto prediction = [](const std::string& method, const DataEntry& d) {
    return fs::path("predictions") / method / d.role / (d.name + ".h5");
  };
  auto lifted = [&](const std::string& tracker, const DataEntry& d) {
    std::vector<fs::path> outputs;
    for (const auto& in : o.interps) outputs.push_back(prediction(tracker + "+" + in, d));
    return outputs;
  };
  const double lift_weight = 0.1 * static_cast<double>(o.interps.size());
  for (const auto& role : kTrackRoles) {
    auto videos = plan.by_role.find(role);
    if (videos == plan.by_role.end()) continue;
    const bool depthless = role == "tapvid3d" && !plan.tapvid3d_has_depth;
    for (const auto& d : videos->second) {
      for (const auto& t : o.trackers_2d) {
        if (depthless) continue;
        const double weight = (t == "oracle2d" ? 0.1 : 1.0) + lift_weight;
        add(0, t, d, FramePoints(d) * weight, lifted(t, d), [t, d, &o] { return Run2dTracker(t, d, o); });
      }
      for (const auto& m : o.methods_3d) {
        if (depthless && NeedsDepth(m)) continue;
        add(0, m, d, FramePoints(d) * 0.1, {prediction(m, d)}, [m, d, &o] { return Run3dMethod(m, d, o); });
      }
      for (const auto& e : plan.externals) {
        auto file = e.file_of.find(d.name);
        if (file == e.file_of.end() || depthless) continue;
        BaselineOptions bo;
        bo.pred2d = file->second;
        bo.coords = e.spec->coords;
        add(0, e.spec->name, d, FramePoints(d) * (0.1 + lift_weight), lifted(e.spec->name, d),
            [name = e.spec->name, d, bo, &o] { return Run2dTracker(name, d, o, bo, "external"); });
      }
    }
  }
  // External 3D predictions, converted anew on every run (cheap, and never stale).
  for (const auto& e : plan.externals_3d) {
    for (const auto& d : plan.result.data) {
      auto file = e.file_of.find(d.name);
      if (file == e.file_of.end()) continue;
      add(1, e.spec->name, d, FramePoints(d) * 0.05, {prediction(e.spec->name, d)},
          [file = file->second, d, spec = e.spec, &o] {
            External3dRead r = ReadExternal3d(file, d, spec->frame);
            r.prediction.method = spec->name;
            Hdf5WriteOptions wo;
            wo.query_mode = r.query_mode;
            WritePredictionHdf5(PredictionPath(o.out_dir, spec->name, d), r.prediction, d.name, wo);
            return 1;
          });
    }
  }
  auto flyingthings = plan.by_role.find("flyingthings");
#ifdef LT3D_HAVE_TRACKER
  // One job per video (in the order of the videos' first jobs: the long ones first), running the
  // video's tracker methods; named "tracker" like a 2D tracker's job that writes every lifting.
  std::vector<std::vector<TrackerJob>> by_video;
  for (const auto& job : plan.tracker_jobs) {
    auto same = std::find_if(by_video.begin(), by_video.end(), [&](const std::vector<TrackerJob>& v) {
      return v.front().data.role == job.data.role && v.front().data.name == job.data.name;
    });
    if (same == by_video.end()) {
      by_video.push_back({job});
    } else {
      same->push_back(job);
    }
  }
  for (const auto& video : by_video) {
    std::vector<fs::path> outputs;
    for (const auto& job : video) {
      outputs.push_back(fs::path("stats") / job.method / job.data.role / (job.data.name + ".json"));
      outputs.push_back(prediction(job.method, job.data));
    }
    add(2, "tracker", video.front().data, FramePoints(video.front().data) * 50 * static_cast<double>(video.size()),
        std::move(outputs), [video, &o] { return RunTrackerVideo(video, o); });
  }
  if (!plan.tracker_methods.empty() && flyingthings != plan.by_role.end()) {
    for (const auto& d : flyingthings->second) {
      add(3, "tracker-stage1", d, PairPoints(d) * 50, {prediction("tracker-stage1", d)},
          [checkpoint = plan.stage1_checkpoint, d, &o] { return RunTrackerSceneFlow(checkpoint, d, o); });
    }
  }
#endif
  if (o.run_sceneflow && HasNeuralSceneFlow() && flyingthings != plan.by_role.end()) {
    for (const auto& est : o.sceneflow_estimators) {
      for (const auto& d : flyingthings->second) {
        add(4, est, d, PairPoints(d) * o.EffectiveSceneFlowIterations(), {prediction(est, d)},
            [est, d, &o] { return RunSceneFlowEstimator(est, d, o); });
      }
    }
  }
  return jobs;
}

// True when every output of the job is there (an output that exists is complete: written atomically).
bool JobDone(const ReproduceJob& job, const fs::path& out) {
  return std::all_of(job.outputs.begin(), job.outputs.end(), [&](const fs::path& p) { return fs::exists(out / p); });
}

// Files written per group of jobs (the stages' notes).
struct JobTally {
  int methods_written = 0;
  int tracker_written = 0;
  int computed = 0;  // jobs that wrote a file
};

// Runs the selected jobs, each group as it always ran. In a shared run each job is made under its
// lock (DIR/locks/jobs/<method>/<role>/<video>.lock), so two processes given the same job do it
// once, and the temporaries a killed process left of its outputs are removed.
JobTally RunJobs(const std::vector<JobRun>& jobs, const std::vector<bool>& selected, const ReproduceOptions& o,
                 const Sharing& sharing) {
  JobTally tally;
  std::vector<int> written(jobs.size(), 0);
  auto run_one = [&](size_t i) {
    const JobRun& j = jobs[i];
    if (!sharing.shared) {
      written[i] = j.run();
      return;
    }
    // External 3D files are converted on every run; the rest is made when missing or forced.
    const bool always = j.group == 1 || o.force;
    MakeOnce(LockPath(o.out_dir, "jobs/" + j.job.Id()), [&] { return !always && JobDone(j.job, o.out_dir); },
             [&] {
               // Under the job's lock: what a killed process left of these outputs goes.
               for (const auto& output : j.job.outputs) RemoveDeadTemporaries(o.out_dir / output);
               written[i] = j.run();
             });
  };
  static const char* kGroupNames[] = {"methods", "external 3D", "3D tracker", "tracker stage-1 scene flow", "scene flow"};
  for (int group = 0; group < 5; ++group) {
    std::vector<size_t> todo;
    for (size_t i = 0; i < jobs.size(); ++i) {
      if (selected[i] && jobs[i].group == group) todo.push_back(i);
    }
    if (todo.empty()) continue;
    Progress progress(kGroupNames[group], static_cast<long>(todo.size()));
    if (group == 2 || group == 3) {
      ParallelForRethrow(static_cast<int>(todo.size()), [&](int k) {
        run_one(todo[k]);
        progress.Tick();
      });
    } else {
      for (size_t i : todo) {
        run_one(i);
        progress.Tick();
      }
    }
    progress.Finish();
  }
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (jobs[i].group == 0) tally.methods_written += written[i];
    if (jobs[i].group == 2) tally.tracker_written += written[i];
    tally.computed += written[i] > 0 ? 1 : 0;
  }
  return tally;
}

// Scores the predictions of every job and writes the results, tables, renders and report.
void Score(Plan& plan, const ReproduceOptions& options, const std::vector<JobRun>& jobs, const JobTally& tally,
           std::chrono::steady_clock::time_point start) {
  ReproduceResult& result = plan.result;
  const fs::path& out = options.out_dir;
  auto& by_role = plan.by_role;
  const auto& real_description = plan.real_description;
  const auto& methods = plan.methods;
  const auto& tracker_methods = plan.tracker_methods;
  const std::string& tracker_absent = plan.tracker_absent;
  const auto& ablation_absent = plan.ablation_absent;
  const std::vector<std::string>& track_roles = kTrackRoles;
  auto runs_on = [&plan](const std::string& method, const std::string& role) { return plan.RunsOn(method, role); };
  result.stages.push_back({"methods", true,
                           fmt::format("{} methods x {} videos ({} predictions computed, the rest cached)",
                                       methods.size() - tracker_methods.size() - plan.externals_3d.size(),
                                       std::accumulate(track_roles.begin(), track_roles.end(), size_t{0},
                                                       [&](size_t n, const std::string& r) { return n + by_role[r].size(); }),
                                       tally.methods_written)});
  for (const auto& e : plan.externals_3d) {
    const auto converted = std::count_if(jobs.begin(), jobs.end(), [&](const JobRun& j) { return j.group == 1 && j.job.method == e.spec->name; });
    result.stages.push_back(
        {"external 3D", true,
         fmt::format("{}: {} files from {} ({} frame for .npz), scored without lifting; {} points NaN where the GT is "
                     "visible (scored as misses)",
                     e.spec->name, converted, e.spec->dir.string(), PointFrameName(e.spec->frame), e.nan_where_visible)});
  }
#ifdef LT3D_HAVE_TRACKER
  const auto& tracker_jobs = plan.tracker_jobs;
  const std::string& tracker_checkpoint = plan.tracker_checkpoint;
  if (!tracker_jobs.empty()) {
    // The compression ratio per kubric video (the selective-decoding table) and the speed.
    std::vector<metrics::MetricMap> per_video;
    double frames = 0, seconds = 0;
    for (const auto& job : tracker_jobs) {
      const nlohmann::json j = nlohmann::json::parse(ReadFileBytes(StatsPath(out, job.method, job.data)));
      frames += j.at("frames").get<double>();
      seconds += j.at("seconds").get<double>();
      if (job.method != "tracker" || job.data.role != "kubric") continue;
      const auto ratios = j.at("compression_ratio_per_level").get<std::vector<double>>();
      metrics::MetricMap values;
      for (size_t l = 0; l < ratios.size(); ++l) values[fmt::format("compression_ratio_level{}", l + 1)] = ratios[l];
      per_video.push_back(values);
    }
    metrics::AggregateOptions ao;
    ao.bootstrap_resamples = options.bootstrap_resamples;
    ao.seed = options.seed;
    if (!per_video.empty()) {
      result.summaries["tracker"]["kubric"]["tracker_bench"] = ToSummaries(metrics::AggregateVideos(per_video, {}, ao));
    }
    result.stages.push_back(
        {"3D tracker", true,
         fmt::format("{} on kubric{}: {} runs ({} computed, the rest cached), a job per video, one per core (the "
                     "video's frames encoded once per backbone); "
                     "{:.2f} frames/s per run (forward + backward passes, as recorded when computed); checkpoint {}",
                     fmt::join(tracker_methods, ", "), fmt::format("{}{}", by_role["odyssey"].empty() ? "" : ", tracker and chain-model on odyssey", by_role["lsfodyssey"].empty() ? "" : ", tracker and chain-model on lsfodyssey"), tracker_jobs.size(), tally.tracker_written,
                     seconds > 0 ? frames / seconds : 0.0, tracker_checkpoint)});
  }
#endif
  if (tracker_methods.empty()) result.stages.push_back({"3D tracker", false, tracker_absent});
  // 3. Metrics.
  std::string per_video_csv = "method,role,video,family,metric,value\n";
  {
    Progress progress("metrics", static_cast<long>(methods.size() * track_roles.size()));
    for (const auto& method : methods) {
      for (const auto& role : track_roles) {
        progress.Tick();
        if (by_role[role].empty() || !runs_on(method, role)) continue;
        EvalOptions eo;
        // The role's folder; TAPVid-3D videos sit one level down, in their source's folder.
        const fs::path first = by_role[role].front().path;
        eo.gt_spec = "hdf5:" + (role == "tapvid3d"     ? first.parent_path().parent_path()
                                : role == "lsfodyssey" ? out / "data" / "real" / "lsfodyssey"
                                                       : first.parent_path())
                                   .string();
        eo.pred = out / "predictions" / method / role;
        eo.families = role == "kubric"     ? std::vector<MetricFamily>{MetricFamily::kSeed3d, MetricFamily::kTapvid2d,
                                                                       MetricFamily::kTapvid3d, MetricFamily::kNovelView,
                                                                       MetricFamily::kHorizon}
                      : role == "tapvid3d" ? std::vector<MetricFamily>{MetricFamily::kSeed3d, MetricFamily::kTapvid3d}
                      : role == "lsfodyssey" ? std::vector<MetricFamily>{MetricFamily::kSeed3d, MetricFamily::kHorizon}
                                           : std::vector<MetricFamily>{MetricFamily::kSeed3d, MetricFamily::kPointOdyssey,
                                                                       MetricFamily::kHorizon};
        eo.bootstrap_resamples = options.bootstrap_resamples;
        eo.seed = options.seed;
        eo.tapvid3d_scaling = metrics::ParseTapvid3dScaling(options.tapvid3d_scaling);
        eo.out = out / "metrics" / method / role / "results.json";
        const EvalResult er = Evaluate(eo);
        for (const auto& f : er.families) result.summaries[method][role][f.family] = ToSummaries(f.aggregate);
        if (role == "tapvid3d") {
          // The benchmark's numbers: the mean of the source means, and each source's mean.
          for (const auto& f : er.families) {
            if (f.family != "tapvid3d") continue;
            auto store = [&](const std::string& key, const metrics::MetricMap& values, int videos) {
              for (const auto& [name, value] : values) {
                result.summaries[method][role][key][name] = {value, std::nan(""), std::nan(""), videos};
              }
            };
            store("tapvid3d_overall", f.overall, static_cast<int>(er.videos.size()));
            for (const auto& [source, values] : f.source_means) {
              const int videos = static_cast<int>(std::count_if(er.videos.begin(), er.videos.end(),
                                                                [&](const VideoResult& v) { return v.source == source; }));
              store("tapvid3d_" + source, values, videos);
            }
          }
        }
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
    result.stages.push_back({"metrics", true, fmt::format("seed3d, tapvid2d, tapvid3d, novel view, accuracy against frames since the query on kubric; seed3d windows, pips2 and frames since the query on odyssey; seed3d and tapvid3d on tapvid3d; seed3d and frames since the query on lsfodyssey; per method under {}", (out / "metrics").string())});
  }
  // 3b. Scene flow on the flyingthings pairs: the tracker's stage 1, and the neural estimators.
  std::vector<std::string> sceneflow_run;
  const std::vector<DataEntry>& flyingthings = by_role["flyingthings"];
  // Scored file by file (a scene-flow evaluation takes one GT file), aggregated over every pair.
  auto score_sceneflow = [&](const std::string& method) {
    std::vector<metrics::MetricMap> per_pair;
    for (const auto& d : flyingthings) {
      EvalOptions eo;
      eo.gt_spec = "hdf5:" + d.path.string();
      eo.pred = PredictionPath(out, method, d);
      eo.families = {MetricFamily::kSceneFlow};
      eo.bootstrap_resamples = 0;
      eo.out = out / "metrics" / method / "flyingthings" / (d.name + ".json");
      const EvalResult er = Evaluate(eo);
      for (const auto& v : er.videos) {
        auto f = v.families.find("sceneflow");
        if (f == v.families.end()) continue;
        per_pair.push_back(f->second);
        for (const auto& [name, value] : f->second) {
          per_video_csv += fmt::format("{},flyingthings,{},sceneflow,{},{}\n", method, v.video, name,
                                       std::isfinite(value) ? fmt::format("{:.17g}", value) : std::string());
        }
      }
    }
    metrics::AggregateOptions ao;
    ao.bootstrap_resamples = options.bootstrap_resamples;
    ao.seed = options.seed;
    result.summaries[method]["flyingthings"]["sceneflow"] = ToSummaries(metrics::AggregateVideos(per_pair, {}, ao));
    sceneflow_run.push_back(method);
  };
#ifdef LT3D_HAVE_TRACKER
  if (!tracker_methods.empty() && !flyingthings.empty()) {
    score_sceneflow("tracker-stage1");
  }
#endif
  const std::string stage1_note = sceneflow_run.empty() ? "" : "the tracker's stage 1 on every pair; ";
  if (!options.run_sceneflow) {
    result.stages.push_back({"scene flow", !sceneflow_run.empty(),
                             stage1_note + "NSFP/FastNSF not run by default (about a CPU minute per 100-iteration fit); "
                                           "run lt3d reproduce --sceneflow"});
  } else if (!HasNeuralSceneFlow()) {
    result.stages.push_back({"scene flow", !sceneflow_run.empty(), stage1_note + "this build has no LibTorch, so no neural scene-flow estimator"});
  } else if (!flyingthings.empty()) {
    for (const auto& est : options.sceneflow_estimators) score_sceneflow(est);
    result.stages.push_back({"scene flow", true,
                             fmt::format("{}, {} flyingthings files, {} iterations per neural fit", fmt::join(sceneflow_run, ", "),
                                         flyingthings.size(), options.EffectiveSceneFlowIterations())});
  }

  // 4. Tables.
  TableContext ctx;
  const auto suite_options = options.EffectiveSuite();
  ctx.data["kubric"] = fmt::format("synthetic kubric test split (seeds {}+, 24 frames, 256x256)", kTestSeedBase);
  ctx.data["odyssey"] = fmt::format("synthetic odyssey test split (seeds {}+, {} frames, 480x270)", kTestSeedBase,
                                    suite_options.odyssey_frames);
  ctx.data["flyingthings"] = fmt::format("synthetic flyingthings test split (seeds {}+)", kTestSeedBase);
  for (const auto& [role, text] : real_description) ctx.data[role] = text;
  for (const auto& [role, v] : by_role) ctx.num_videos[role] = static_cast<int>(v.size());
  // The scene-flow table's unit is the pair.
  int num_pairs = 0;
  for (const auto& d : by_role["flyingthings"]) num_pairs += d.num_tracks;
  ctx.num_videos["flyingthings"] = num_pairs;
  ctx.data["flyingthings"] += fmt::format(", {} scenes, pairs scored one by one", by_role["flyingthings"].size());
  ctx.trackers_2d = options.trackers_2d;
  // The paper's external trackers fill their own rows; other external names get rows like the
  // built-in 2D trackers.
  for (const std::string name : {"tapir", "cotracker", "pips"}) {
    for (const auto& in : {"bilinear", "nearest", "edge-aware"}) {
      ctx.absent[name + "+" + in] = fmt::format(
          "external predictions not given (lt3d reproduce --external {}=DIR, a <video>.npz per video)", name);
    }
  }
  for (const auto& e : options.external) {
    for (const auto& in : options.interps) ctx.absent.erase(e.name + "+" + in);
    if (e.name != "tapir" && e.name != "cotracker" && e.name != "pips") ctx.trackers_2d.push_back(e.name);
  }
  ctx.tapvid3d_scaling = options.tapvid3d_scaling;
  ctx.published_tapvid3d = PublishedTapvid3dRows();
  ctx.interps = options.interps;
  ctx.methods_3d = options.methods_3d;
  for (const auto& e : options.external_3d) ctx.externals_3d.push_back(e.name);
  result.external_3d_methods = ctx.externals_3d;
  for (const auto& peer : External3dPeers()) {
    ctx.absent[peer] = fmt::format(
        "external 3D predictions not given (lt3d reproduce --external-3d {}=DIR, a <video>.npz per video; "
        "docs/external.md)", peer);
  }
  for (const auto& e : options.external_3d) ctx.absent.erase(e.name);
  if (!by_role["tapvid3d"].empty()) {
    for (const auto& m : methods) {
      if (runs_on(m, "tapvid3d")) continue;
      const bool is_tracker = std::find(tracker_methods.begin(), tracker_methods.end(), m) != tracker_methods.end();
      ctx.absent_in_role["tapvid3d"][m] =
          is_tracker ? "reproduce does not run the tracker on TAPVid-3D"
                     : "needs depth, which TAPVid-3D does not ship (lt3d reproduce --depth DIR, a <source>/<video>.npy of "
                       "(T,H,W) metres per video)";
    }
    for (const std::string m : {"tracker", "chain-model"}) {
      if (!ctx.absent.count(m)) ctx.absent_in_role["tapvid3d"][m] = "reproduce does not run the tracker on TAPVid-3D";
    }
  }
  for (const auto& [m, why] : ablation_absent) ctx.absent[m] = why;
  if (tracker_methods.empty()) {
    ctx.absent["tracker"] = tracker_absent;
    ctx.absent["chain-model"] = tracker_absent;
    ctx.absent["tracker-stage1"] = tracker_absent;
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
    const Sequence seq = ReadVideo(d.path);
    std::vector<std::string> render_methods;
    for (const auto& t : options.trackers_2d) render_methods.push_back(t + "+" + options.interps.front());
    for (const auto& m : options.methods_3d) render_methods.push_back(m);
    for (const auto& m : tracker_methods) {
      if (m == "chain-model" || m == "tracker") render_methods.push_back(m);
    }
    for (const auto& m : render_methods) {
      std::string stem = d.name + "_" + m;
      std::replace(stem.begin(), stem.end(), '/', '_');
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
}

}  // namespace


ReproduceResult RunReproduce(const ReproduceOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "reproduce: {}", why);
  const auto start = std::chrono::steady_clock::now();
  Plan plan = MakePlan(options, Sharing{});
  const std::vector<JobRun> jobs = PlanJobs(plan, options);
  const JobTally tally = RunJobs(jobs, std::vector<bool>(jobs.size(), true), options, Sharing{});
  Score(plan, options, jobs, tally, start);
  return std::move(plan.result);
}

namespace {

fs::path ManifestPath(const fs::path& out) { return out / "shards.json"; }

// The jobs, each with its owner among the manifest's shards, and those not done.
ShardProgress ProgressOf(const std::vector<JobRun>& runs, const ReproduceOptions& options) {
  ShardProgress progress;
  for (const auto& r : runs) progress.jobs.push_back(r.job);
  const fs::path manifest_path = ManifestPath(options.out_dir);
  if (fs::exists(manifest_path)) {
    nlohmann::json manifest;
    try {
      manifest = nlohmann::json::parse(ReadFileBytes(manifest_path));
      progress.num_shards = manifest.at("num_shards").get<int>();
    } catch (const nlohmann::json::exception& e) {
      throw FormatError(fmt::format("{}: not a shard manifest of lt3d reproduce --shard ({})", manifest_path.string(), e.what()));
    }
    std::map<std::string, int> owner;
    for (const auto& j : manifest.at("jobs")) owner[j.at("id").get<std::string>()] = j.at("shard").get<int>();
    std::set<std::string> ids;
    for (auto& job : progress.jobs) {
      ids.insert(job.Id());
      auto it = owner.find(job.Id());
      LT3D_CHECK_INPUT(it != owner.end(), InvalidArgument,
                       "reproduce: {} lists {} jobs and not {} of these options: the shards ran with other options "
                       "(give the merge the shards' options)",
                       manifest_path.string(), owner.size(), job.Id());
      job.shard = it->second;
    }
    for (const auto& [id, shard] : owner) {
      LT3D_CHECK_INPUT(ids.count(id) > 0, InvalidArgument,
                       "reproduce: {} lists job {}, which these options do not make: the shards ran with other options "
                       "(give the merge the shards' options)",
                       manifest_path.string(), id);
    }
  }
  for (const auto& job : progress.jobs) {
    if (!JobDone(job, options.out_dir)) progress.missing.push_back(job);
  }
  return progress;
}

}  // namespace

std::string ShardProgress::Describe(const fs::path& out_dir) const {
  if (missing.empty()) return fmt::format("all {} jobs are done in {}", jobs.size(), out_dir.string());
  std::vector<std::string> names;
  for (size_t i = 0; i < missing.size() && i < 20; ++i) {
    names.push_back(num_shards > 0 ? fmt::format("{} (shard {}/{})", missing[i].Id(), missing[i].shard, num_shards)
                                   : missing[i].Id());
  }
  std::string text = fmt::format("{} of {} jobs are missing in {}: {}{}", missing.size(), jobs.size(), out_dir.string(),
                                 fmt::join(names, ", "), missing.size() > 20 ? fmt::format(" and {} more", missing.size() - 20) : "");
  if (num_shards == 0) {
    text += fmt::format(" (no shard manifest {}: run lt3d reproduce --shard K/N with these options first)",
                        ManifestPath(out_dir).string());
  } else {
    std::set<int> shards;
    for (const auto& job : missing) shards.insert(job.shard);
    text += fmt::format("; rerun shard{} {} of {} with the same options", shards.size() == 1 ? "" : "s",
                        fmt::join(shards, ", "), num_shards);
  }
  return text;
}

nlohmann::json ShardResult::ToJson() const {
  nlohmann::json j = {{"shard", shard.Name()}, {"total_jobs", total_jobs}, {"total_cost", total_cost},
                      {"computed", computed}, {"seconds", seconds}};
  j["jobs"] = nlohmann::json::array();
  for (const auto& job : jobs) j["jobs"].push_back({{"id", job.Id()}, {"cost", job.cost}});
  return j;
}

std::string ShardResult::Summary() const {
  double cost = 0;
  for (const auto& job : jobs) cost += job.cost;
  return fmt::format("shard {}: {} of {} jobs ({:.1f}% of the estimated cost), {} computed now, {} found done; {:.1f} s\n"
                     "when every shard is done: lt3d reproduce --merge with the same options\n",
                     shard.Name(), jobs.size(), total_jobs, total_cost > 0 ? 100 * cost / total_cost : 0.0, computed,
                     static_cast<int>(jobs.size()) - computed, seconds);
}

ShardResult RunReproduceShard(const ReproduceOptions& options, const ShardSpec& shard) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "reproduce: {}", why);
  LT3D_CHECK_INPUT(shard.count > 0 && shard.index >= 0 && shard.index < shard.count, InvalidArgument,
                   "reproduce --shard {}: expected 0 <= K < N", shard.Name());
  const auto start = std::chrono::steady_clock::now();
  const Sharing sharing{true, shard};
  Plan plan = MakePlan(options, sharing);
  const std::vector<JobRun> runs = PlanJobs(plan, options);
  std::vector<double> costs;
  for (const auto& r : runs) costs.push_back(r.job.cost);
  const std::vector<int> owner = AssignShards(costs, shard.count);
  // Every shard writes the same manifest (the merge names the missing jobs' owners from it).
  nlohmann::json manifest = {{"schema", "lt3d-shards-1"}, {"num_shards", shard.count}, {"jobs", nlohmann::json::array()}};
  ShardResult result;
  result.shard = shard;
  result.total_jobs = static_cast<int>(runs.size());
  std::vector<bool> selected(runs.size(), false);
  for (size_t i = 0; i < runs.size(); ++i) {
    manifest["jobs"].push_back({{"id", runs[i].job.Id()}, {"shard", owner[i]}, {"cost", runs[i].job.cost}});
    result.total_cost += runs[i].job.cost;
    selected[i] = owner[i] == shard.index;
    if (selected[i]) {
      result.jobs.push_back(runs[i].job);
      result.jobs.back().shard = shard.index;
    }
  }
  WriteFileAtomic(ManifestPath(options.out_dir), manifest.dump(1) + "\n");
  result.computed = RunJobs(runs, selected, options, sharing).computed;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

ShardProgress CheckShards(const ReproduceOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "reproduce: {}", why);
  Plan plan = MakePlan(options, Sharing{true, {}});
  return ProgressOf(PlanJobs(plan, options), options);
}

ReproduceResult MergeReproduce(const ReproduceOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "reproduce: {}", why);
  const auto start = std::chrono::steady_clock::now();
  Plan plan = MakePlan(options, Sharing{true, {}});
  const std::vector<JobRun> runs = PlanJobs(plan, options);
  const ShardProgress progress = ProgressOf(runs, options);
  LT3D_CHECK_INPUT(progress.missing.empty(), IoError, "reproduce --merge: {}", progress.Describe(options.out_dir));
  Score(plan, options, runs, JobTally{}, start);
  return std::move(plan.result);
}

}  // namespace lt3d
