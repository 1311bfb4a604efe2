// `lt3d reproduce`: the benchmark end to end on the embedded synthetic suite — data, every method,
// every metric, the paper's tables and the HTML report. Every stage caches its outputs per
// (method, video) under the output folder (atomic files: a file that exists is complete), so an
// interrupted run resumes where it stopped and reaches the same numbers.
//
// Output layout (DIR = ReproduceOptions::out_dir):
//   DIR/data/<role>/<video>.h5                 synthetic test videos (docs/hdf5_schema.md)
//   DIR/predictions/<method>/<role>/<video>.h5 canonical prediction files
//   DIR/metrics/<method>/<role>/results.json   `lt3d eval` bundles (+ results_per_video.csv)
//   DIR/results.json                           every method's aggregated metrics and the tables
//   DIR/results_per_video.csv                  long format: method,role,video,family,metric,value
//   DIR/tables/<table>.md, .tex; DIR/tables.md the paper's tables beside the harness's numbers
//   DIR/report.html                            tables, plots and trajectory renders
//   DIR/reproduce.json                         what ran: data, stages and their status
#pragma once

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "baselines/external2d.h"
#include "loaders/prediction_io.h"
#include "reports/shard.h"
#include "reports/suite.h"
#include "reports/tables.h"

namespace lt3d::reports {

// Externally computed 2D predictions (TAPIR, CoTracker, PIPS++, ...), lifted like the built-in 2D
// trackers. `dir` holds one file per video, named after it: <video>.npz (the TAPIR / CoTracker
// layouts of core/prediction_file.h) or <video>.h5 (an lt3d prediction), e.g.
// kubric_seed2000000.npz. Named tapir, cotracker or pips, they fill the paper's rows of those
// trackers; any other name gets rows of its own.
struct ExternalPredictions {
  std::string name;
  std::filesystem::path dir;
  CoordConvention coords = CoordConvention::kPixel;  // of .npz files (core/prediction_file.h)
  // "NAME=DIR" or "NAME=DIR:COORDS"; InvalidArgument naming the expected form otherwise.
  static ExternalPredictions Parse(const std::string& text);
};

// Externally computed 3D predictions (SpatialTracker, DELTA, TAPIP3D, SceneTracker, CoTracker3 or
// any other 3D tracker), scored directly, without lifting, in every 3D table. `dir` holds one file
// per video, named after it: <video>.npz in the TAPVid-3D layout (`tracks_XYZ` (T,N,3) and
// `visibility` (T,N), in each frame's camera frame by default, or in the GT's world frame with
// `world`) or an lt3d prediction <video>.h5 (world frame). docs/external.md says how each peer's
// own output becomes this layout. Named after a peer (External3dPeers()), they fill that peer's
// labelled row; any other name gets a row of its own.
struct External3dPredictions {
  std::string name;
  std::filesystem::path dir;
  PointFrame frame = PointFrame::kCamera;  // of .npz files
  // "NAME=DIR", "NAME=DIR:camera" or "NAME=DIR:world"; InvalidArgument naming the form otherwise.
  static External3dPredictions Parse(const std::string& text);
};

// The 3D trackers whose rows the tables label: spatialtracker, delta, tapip3d, scenetracker,
// cotracker3.
const std::vector<std::string>& External3dPeers();

struct ReproduceOptions {
  std::filesystem::path out_dir = "results";
  // Where the videos come from: "synthetic" (the embedded suite) and real datasets under the data
  // root, by their data_manifest names, in the role whose tables they fill: "kubric" (its
  // validation split, the one TapVid-Kubric evaluates) takes the kubric role, "pointodyssey" (its
  // test split) the odyssey role. A real dataset replaces the synthetic videos of its role; its
  // videos are converted once to canonical HDF5 under DIR/data/real/<name>.
  std::vector<std::string> suites = {"synthetic"};
  std::string data_root;  // empty: loaders' DataRoot() ($LT3D_DATA_ROOT, else ~/lt3d_data)
  // "tapvid3d" in suites: the TAPVid-3D videos of <data root>/tapvid3d/<split>/{adt,drivetrack,
  // pstudio}/*.npz fill the TAPVid-3D table per source and overall (the tapvid3d role). They ship
  // no depth maps: the methods that need depth (lifted 2D trackers, chain-gt) run there only with
  // depth_dir, one <source>/<video>.npy (or .npz with key 'depth') of (T,H,W) metres per video;
  // static and the external 3D trackers run in any case; the tracker does not run there.
  std::string tapvid3d_split = "minival";  // or "full_eval"
  std::filesystem::path depth_dir;
  // The TAPVid-3D metrics' scaling of each prediction (metrics/tapvid3d.h names; the official
  // benchmark's is median; local_neighborhood is trackwise only and refused).
  std::string tapvid3d_scaling = "median";
  bool quick = false;  // the reduced CI suite (SuiteOptions::Quick())
  SuiteOptions suite;  // used when quick is false
  bool force = false;  // recompute cached outputs
  // 2D trackers lifted to 3D (baselines/registry.h names) and the 3D methods run on every video.
  std::vector<std::string> trackers_2d = {"oracle2d", "klt", "dis"};
  std::vector<std::string> interps = {"bilinear", "nearest", "edge-aware"};
  std::vector<std::string> methods_3d = {"chain-gt", "static"};
  std::vector<ExternalPredictions> external;  // each lifted with every interpolation
  std::vector<External3dPredictions> external_3d;  // each scored as it is
  // The paper's tracker ("tracker"), its stage-1 network chained ("chain-model") and run per pair
  // on the flyingthings pairs ("tracker-stage1"), and the stage-2 ablations whose checkpoints are in
  // ablations_dir (TrackerAblations()). Run in builds with the tracker (LibTorch) when the
  // checkpoint exists, one video per core; --quick leaves them out, since its golden results hold
  // only methods whose numbers do not depend on LibTorch's CPU kernels.
  bool run_tracker = true;
  std::filesystem::path ablations_dir;  // empty: <the checkpoint's folder>/ablations
  // Neural scene-flow estimators scored on the flyingthings pairs (builds with LibTorch), and
  // their optimisation budget per pair (the paper's protocol allows 5000 iterations). Off by
  // default: one 100-iteration fit of 8,192 points takes about a CPU minute here.
  bool run_sceneflow = false;
  std::vector<std::string> sceneflow_estimators = {"nsfp", "fastnsf"};
  int sceneflow_iterations = 500;
  std::filesystem::path checkpoint;
  // Retrain the cpu model (stage 1, then stage 2) into DIR/model and use it.
  bool retrain = false;
  int bootstrap_resamples = 1000;
  uint64_t seed = 0;

  std::string Validate() const;
  SuiteOptions EffectiveSuite() const { return quick ? SuiteOptions::Quick() : suite; }
  // --quick bounds the neural scene-flow fits to 100 iterations per pair.
  bool EffectiveRunTracker() const { return run_tracker && !quick; }
  int EffectiveSceneFlowIterations() const { return quick ? std::min(100, sceneflow_iterations) : sceneflow_iterations; }
};

// The stage-2 ablations reproduce scores: method id and the sub-folder of ablations_dir holding its
// track.pt (what `lt3d train --stage track --init ... --out DIR/<folder> --<switch>` writes).
struct TrackerAblation {
  std::string method;  // "tracker-single-appearance", ...
  std::string folder;  // "single-appearance", ...
  std::string train_switch;  // "--single-appearance", ...
};
const std::vector<TrackerAblation>& TrackerAblations();

struct DataEntry {
  std::string role;
  std::string name;
  std::filesystem::path path;
  int num_frames = 0;
  int num_tracks = 0;  // scene-flow files: number of pairs
  bool cached = false;  // found complete from an earlier run
};

struct StageStatus {
  std::string name;
  bool ran = false;
  std::string note;  // what it did, or why it did not run
};

// Aggregated values of one metric (see metrics/aggregate.h MetricSummary).
struct SummaryValue {
  double mean = std::nan("");
  double ci_low = std::nan("");
  double ci_high = std::nan("");
  int num_videos = 0;
};
// method -> role -> family -> metric -> summary.
using HarnessSummaries =
    std::map<std::string, std::map<std::string, std::map<std::string, std::map<std::string, SummaryValue>>>>;

struct ReproduceResult {
  std::vector<DataEntry> data;
  std::vector<StageStatus> stages;
  HarnessSummaries summaries;
  // method -> per-video 3D δavg on the kubric videos (the report's distribution plot).
  std::map<std::string, std::vector<double>> kubric_delta_avg_per_video;
  std::vector<Table> tables;
  std::vector<std::string> external_3d_methods;  // the run's --external-3d names (the report's families)
  std::vector<std::filesystem::path> renders;  // trajectory renders (PNG, MP4), relative to out_dir
  double seconds = 0;

  nlohmann::json ToJson() const;
  // A few lines for the terminal.
  std::string Summary() const;
};

ReproduceResult RunReproduce(const ReproduceOptions& options);

// What one shard did (RunReproduceShard).
struct ShardResult {
  ShardSpec shard;
  int total_jobs = 0;
  double total_cost = 0;
  std::vector<ReproduceJob> jobs;  // this shard's, in the run's order
  int computed = 0;  // jobs that wrote a file now (the rest were found done)
  double seconds = 0;

  nlohmann::json ToJson() const;
  std::string Summary() const;
};

// Sharded runs over machines that share the output folder (README, "Sharding and Slurm"):
// RunReproduceShard makes the data (shared work: every file made once among the shards at work,
// under locks in DIR/locks, core/file_lock.h), records the shard count and every job's owner in
// DIR/shards.json, and runs its own share of the (method, video) jobs (AssignShards over the
// job list, which the same options make the same in every shard); it scores nothing and writes no
// results, tables or report. Two shards given the same K do each job once; a shard killed
// mid-job and run again resumes from the per-job cache.
ShardResult RunReproduceShard(const ReproduceOptions& options, const ShardSpec& shard);

// The jobs of a sharded run with the same options, and those whose outputs are not all there
// (each with its owner from DIR/shards.json). InvalidArgument when DIR/shards.json lists other
// jobs than these options make (the shards ran with other options).
struct ShardProgress {
  int num_shards = 0;  // from DIR/shards.json; 0 when no shard ran here
  std::vector<ReproduceJob> jobs;
  std::vector<ReproduceJob> missing;
  std::string Describe(const std::filesystem::path& out_dir) const;  // one line
};
ShardProgress CheckShards(const ReproduceOptions& options);

// Scores the shards' cache and writes what RunReproduce writes (results.json, tables, per-video
// CSV, report), with the same numbers and bytes; IoError listing the missing jobs and their shards
// (ShardProgress::Describe) when a job is not done, before anything is written.
ReproduceResult MergeReproduce(const ReproduceOptions& options);

}  // namespace lt3d::reports
