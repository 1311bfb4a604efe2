#include "reports/paper_tables.h"

#include <algorithm>

#include <fmt/format.h>

namespace lt3d::reports {

namespace {

using Values = std::vector<std::optional<double>>;
constexpr std::nullopt_t kNone = std::nullopt;

// The harness cell of (method, role, family, metric), or missing with the reason.
Cell Lookup(const HarnessSummaries& s, const TableContext& ctx, const std::string& method, const std::string& role,
            const std::string& family, const std::string& metric) {
  auto absent = ctx.absent.find(method);
  if (absent != ctx.absent.end()) return Cell::Missing(absent->second);
  auto role_absent = ctx.absent_in_role.find(role);
  if (role_absent != ctx.absent_in_role.end()) {
    auto why = role_absent->second.find(method);
    if (why != role_absent->second.end()) return Cell::Missing(why->second);
  }
  auto m = s.find(method);
  if (m == s.end()) return Cell::Missing(fmt::format("{} was not run", method));
  auto r = m->second.find(role);
  if (r == m->second.end()) return Cell::Missing(fmt::format("no {} videos in this run", role));
  auto f = r->second.find(family);
  if (f == r->second.end()) return Cell::Missing(fmt::format("{} metrics were not computed", family));
  auto v = f->second.find(metric);
  if (v == f->second.end() || !std::isfinite(v->second.mean)) {
    return Cell::Missing(fmt::format("{} undefined on this data", metric));
  }
  Cell c;
  c.value = v->second.mean;
  c.ci_low = v->second.ci_low;
  c.ci_high = v->second.ci_high;
  return c;
}

struct ColumnSource {
  Column column;
  std::string family;
};

// The moving/static split of the 3D δ (metrics/seed3d.h) that every 3D table shows beside its
// own columns, with `prefix` before each label ("3D " or "").
std::vector<ColumnSource> MotionSplitColumns(const std::string& prefix) {
  return {{{"delta_avg_moving", prefix + "δavg moving"}, "seed3d"},
          {{"delta_avg_static", prefix + "δavg static"}, "seed3d"},
          {{"delta_avg_occluded_moving", prefix + "δavg occ moving"}, "seed3d"}};
}

std::vector<ColumnSource> WithMotionSplit(std::vector<ColumnSource> cols, const std::string& prefix) {
  for (auto& c : MotionSplitColumns(prefix)) cols.push_back(std::move(c));
  return cols;
}

constexpr const char* kMotionNote =
    "moving / static: the GT points more / not more than 1 cm from their track's query point "
    "(docs/metrics.md); 'queries held still' is exact on the static ones.";

Row MakeRow(const std::string& label, const std::string& paper_method, Values paper, const std::string& method,
            const std::string& role, const std::vector<ColumnSource>& cols, const HarnessSummaries& s,
            const TableContext& ctx) {
  Row row;
  row.method = label;
  row.paper_method = paper_method;
  row.paper = std::move(paper);
  row.paper.resize(cols.size());
  for (const auto& c : cols) {
    row.harness.push_back(method.empty() ? Cell::Missing("not run by the harness")
                                         : Lookup(s, ctx, method, role, c.family, c.column.key));
  }
  return row;
}

Table MakeTable(const std::string& id, const std::string& title, const std::string& role,
                const std::vector<ColumnSource>& cols, const TableContext& ctx) {
  Table t;
  t.id = id;
  t.title = title;
  auto d = ctx.data.find(role);
  t.data = d != ctx.data.end() ? d->second : role;
  auto n = ctx.num_videos.find(role);
  t.num_videos = n != ctx.num_videos.end() ? n->second : 0;
  for (const auto& c : cols) t.columns.push_back(c.column);
  return t;
}

}  // namespace

std::string MethodLabel(const std::string& id) {
  static const std::map<std::string, std::string> trackers = {
      {"oracle2d", "Oracle 2D + noise"}, {"klt", "KLT"},         {"dis", "DIS flow chaining"},
      {"tapir", "TAPIR (external)"},      {"cotracker", "CoTracker (external)"}, {"pips", "PIPS++ (external)"}};
  static const std::map<std::string, std::string> fixed = {
      {"chain-gt", "Chaining GT flow + noise (oracle)"},
      {"chain-model", "Scene-flow chaining (stage-1 model)"},
      {"static", "queries held still"},
      {"tracker", "lt3d tracker (the paper's method + static gate + 2D-flow cue)"}};
  static const std::map<std::string, std::string> peers_3d = {
      {"spatialtracker", "SpatialTracker"}, {"delta", "DELTA"}, {"tapip3d", "TAPIP3D"},
      {"scenetracker", "SceneTracker"},     {"cotracker3", "CoTracker3"}};
  auto f = fixed.find(id);
  if (f != fixed.end()) return f->second;
  auto peer = peers_3d.find(id);
  if (peer != peers_3d.end()) return peer->second + " (external 3D)";
  const auto plus = id.find('+');
  if (plus != std::string::npos) {
    auto t = trackers.find(id.substr(0, plus));
    const std::string tracker = t != trackers.end() ? t->second : id.substr(0, plus);
    return fmt::format("{} + {} depth", tracker, id.substr(plus + 1));
  }
  return id;
}

namespace {

std::string External3dLabel(const std::string& name) {
  const std::string label = MethodLabel(name);
  return label == name ? name + " (external 3D)" : label;
}

// The rows every 3D table ends with: the built-in 3D methods, then the external 3D trackers
// (labelled "NAME (external 3D)" unless a peer's label applies).
void Add3dRows(Table& t, const std::string& role, const std::vector<ColumnSource>& cols, const HarnessSummaries& s,
               const TableContext& ctx) {
  for (const auto& m : ctx.methods_3d) t.rows.push_back(MakeRow(MethodLabel(m), "", {}, m, role, cols, s, ctx));
  for (const auto& m : ctx.externals_3d) t.rows.push_back(MakeRow(External3dLabel(m), "", {}, m, role, cols, s, ctx));
}

// The peers' 3D trackers not given in this run keep their rows, missing with how to give them.
void AddMissingPeerRows(Table& t, const std::string& role, const std::vector<ColumnSource>& cols, const HarnessSummaries& s,
                        const TableContext& ctx) {
  for (const auto& peer : External3dPeers()) {
    if (std::find(ctx.externals_3d.begin(), ctx.externals_3d.end(), peer) == ctx.externals_3d.end()) {
      t.rows.push_back(MakeRow(External3dLabel(peer), "", {}, peer, role, cols, s, ctx));
    }
  }
}

// The published rows of the TAPVid-3D table after its computed ones: their numbers in the
// reference ("published") columns of each group (a table without groups shows the published
// average), every lt3d cell missing with the row's source, and a note saying what data they are
// on, since it is not the data the lt3d columns were computed on.
void AddPublishedRows(Table& t, const std::vector<std::string>& groups, const std::vector<PublishedRow>& published,
                      bool real) {
  if (published.empty()) return;
  std::vector<std::string> sources;
  for (const auto& p : published) {
    Row row;
    row.method = fmt::format("{} (published: arXiv {}, {})", p.label, p.arxiv, p.table);
    row.paper_method = p.label;
    row.harness.assign(t.columns.size(),
                       Cell::Missing(fmt::format("published in {}, TAPVid-3D split: {}; depth: {}; scaling: {}{}; not "
                                                 "computed by lt3d", p.Source(), p.split, p.depth, p.scaling,
                                                 p.note.empty() ? "" : "; " + p.note)));
    for (const auto& g : groups) {
      auto group = p.values.find(g.empty() ? "overall" : g);
      for (const std::string metric : {"average_jaccard", "average_pts_within_thresh", "occlusion_accuracy"}) {
        std::optional<double> value;
        if (group != p.values.end()) {
          auto v = group->second.find(metric);
          if (v != group->second.end()) value = v->second;
        }
        row.paper.push_back(value);
      }
    }
    t.rows.push_back(std::move(row));
    const std::string source = fmt::format("arXiv {} {} ({})", p.arxiv, p.table, p.split);
    if (std::find(sources.begin(), sources.end(), source) == sources.end()) sources.push_back(source);
  }
  t.notes.push_back(fmt::format(
      "Published rows: the numbers the papers named in each row printed on the TAPVid-3D benchmark's own videos ({}), with "
      "estimated depth; they fill the 'published' columns only and are context, not comparable to the lt3d columns{}. "
      "Sources and transcriptions: reports/published/tapvid3d.json.",
      fmt::join(sources, "; "),
      real ? ", which were computed on the videos named above (their split and depth)"
           : ", which were computed on the synthetic videos named above; without per-source columns they show each "
             "row's published average"));
}

}  // namespace

std::vector<Table> BuildPaperTables(const HarnessSummaries& s, const TableContext& ctx) {
  std::vector<Table> tables;
  const std::string first_interp = ctx.interps.empty() ? "bilinear" : ctx.interps.front();

  // 3D Kubric.
  {
    const std::vector<ColumnSource> cols = WithMotionSplit({{{"occlusion_accuracy", "OA"}, "seed3d"},
                                                            {{"delta_avg", "3D δavg"}, "seed3d"},
                                                            {{"delta_avg_occluded", "3D δavg occ"}, "seed3d"}},
                                                           "");
    Table t = MakeTable("kubric3d", "3D Kubric", "kubric", cols, ctx);
    t.rows.push_back(MakeRow("TAPIR, lifted (bilinear)", "TAPIR", {96.5, 46.9, 3.8}, "tapir+bilinear", "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow("CoTracker, lifted (bilinear)", "CoTracker", {92.5, 57.8, 8.7}, "cotracker+bilinear", "kubric",
                             cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("chain-model"), "Scene flow chaining", {kNone, 45.6, 5.6}, "chain-model",
                             "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "Ours", {93.4, 73.8, 44.4}, "tracker", "kubric", cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      const std::string id = tr + "+" + first_interp;
      t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, "kubric", cols, s, ctx));
    }
    Add3dRows(t, "kubric", cols, s, ctx);
    // The peers' 3D trackers keep their rows here, missing with how to give them, when not given.
    AddMissingPeerRows(t, "kubric", cols, s, ctx);
    t.notes.push_back("OA of a 2D-lifted method is its 2D tracker's occlusion accuracy; δ in 1-16 cm, query frames excluded (strided).");
    t.notes.push_back(kMotionNote);
    tables.push_back(t);
  }

  // Interpolation ablation.
  {
    const std::vector<ColumnSource> cols = WithMotionSplit({{{"occlusion_accuracy", "OA"}, "seed3d"},
                                                            {{"delta_avg", "3D δavg"}, "seed3d"},
                                                            {{"delta_avg_occluded", "3D δavg occ"}, "seed3d"}},
                                                           "");
    Table t = MakeTable("interp", "Interpolation ablation (depth sampling of 2D tracks)", "kubric", cols, ctx);
    const std::vector<std::tuple<std::string, std::string, Values, std::string>> paper = {
        {"CoTracker, bilinear (BI)", "CoTracker BI", {92.5, 57.8, 8.7}, "cotracker+bilinear"},
        {"CoTracker, nearest (NI)", "CoTracker NI", {92.5, 58.7, 9.7}, "cotracker+nearest"},
        {"TAPIR, bilinear (BI)", "TAPIR BI", {96.5, 46.9, 3.8}, "tapir+bilinear"},
        {"TAPIR, nearest (NI)", "TAPIR NI", {96.5, 47.8, 4.4}, "tapir+nearest"}};
    for (const auto& [label, pm, values, id] : paper) t.rows.push_back(MakeRow(label, pm, values, id, "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "Ours", {93.4, 73.1, 44.0}, "tracker", "kubric", cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      for (const auto& in : ctx.interps) {
        const std::string id = tr + "+" + in;
        t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, "kubric", cols, s, ctx));
      }
    }
    for (const auto& m : ctx.methods_3d) {
      if (m == "static") t.rows.push_back(MakeRow(MethodLabel(m), "", {}, m, "kubric", cols, s, ctx));
    }
    t.notes.push_back("edge-aware is lt3d's addition: at a depth discontinuity it takes the corner depth closest to the track's previous depth.");
    t.notes.push_back(kMotionNote);
    tables.push_back(t);
  }

  // 3D PointOdyssey windows.
  {
    std::vector<ColumnSource> cols;
    for (const std::string w : {"128", "512", "full"}) {
      cols.push_back({{"survival_rate_" + w, "SR " + w}, "odyssey_windows"});
      cols.push_back({{"delta_avg_" + w, "δavg " + w}, "odyssey_windows"});
    }
    cols.push_back({{"delta_avg_moving_full", "δavg moving full"}, "odyssey_windows"});
    cols.push_back({{"delta_avg_static_full", "δavg static full"}, "odyssey_windows"});
    Table t = MakeTable("odyssey3d", "3D PointOdyssey (first 128 / 512 frames, full sequence)", "odyssey", cols, ctx);
    t.rows.push_back(MakeRow("PIPS++, lifted", "PIPS++", {64.4, 35.0, 39.7, 26.4, 16.0, 14.0}, "pips+bilinear", "odyssey",
                             cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "Ours", {91.0, 65.1, 82.6, 52.0, 68.5, 35.0}, "tracker",
                             "odyssey", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("chain-model"), "", {}, "chain-model", "odyssey", cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      const std::string id = tr + "+" + first_interp;
      t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, "odyssey", cols, s, ctx));
    }
    Add3dRows(t, "odyssey", cols, s, ctx);
    t.notes.push_back("Queries at frame 0; SR = survival rate at 50 cm; δavg over visible points. A window longer than the videos is missing.");
    t.notes.push_back(kMotionNote);
    tables.push_back(t);
  }

  // 3D LSFOdyssey: the seed paper's 3D metrics on the LSFOdyssey test videos, only when the run has
  // them (--suite lsfodyssey). The paper reports no LSFOdyssey numbers.
  if (auto n = ctx.num_videos.find("lsfodyssey"); n != ctx.num_videos.end() && n->second > 0) {
    const std::vector<ColumnSource> cols = WithMotionSplit({{{"occlusion_accuracy", "OA"}, "seed3d"},
                                                            {{"delta_avg", "3D δavg"}, "seed3d"},
                                                            {{"delta_avg_occluded", "3D δavg occ"}, "seed3d"},
                                                            {{"survival_rate", "SR"}, "seed3d"}},
                                                           "");
    Table t = MakeTable("lsfodyssey3d", "3D LSFOdyssey (seed paper's 3D metrics)", "lsfodyssey", cols, ctx);
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "", {}, "tracker", "lsfodyssey", cols, s, ctx));
    t.rows.push_back(MakeRow("lt3d tracker without the 2D-flow cue", "", {}, "tracker-no-flow-cue", "lsfodyssey", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("chain-model"), "", {}, "chain-model", "lsfodyssey", cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      const std::string id = tr + "+" + first_interp;
      t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, "lsfodyssey", cols, s, ctx));
    }
    Add3dRows(t, "lsfodyssey", cols, s, ctx);
    AddMissingPeerRows(t, "lsfodyssey", cols, s, ctx);
    t.notes.push_back("Queries at each track's first visible frame ('first'); δ in 1-16 cm over GT-visible points, SR = "
                      "survival rate at 50 cm (spec/metrics.md section 1), in the world frame of the videos' extrinsics.");
    t.notes.push_back("SceneTracker's own LSFOdyssey numbers (its run_test.py: 3D accuracy within 10/20/40/80 cm, EPE3D, "
                      "3D survival at 50 cm, in the camera frame) are another protocol, not computed here.");
    t.notes.push_back(kMotionNote);
    tables.push_back(t);
  }

  // 2D Kubric.
  {
    const std::vector<ColumnSource> cols = {{{"occlusion_accuracy", "OA"}, "tapvid2d"},
                                            {{"average_pts_within_thresh", "2D δavg"}, "tapvid2d"},
                                            {{"average_jaccard", "AJ"}, "tapvid2d"},
                                            {{"delta_avg_occluded_2d", "2D δavg occ"}, "tapvid2d_occluded"}};
    Table t = MakeTable("kubric2d", "2D Kubric (TAP-Vid metrics, 256x256)", "kubric", cols, ctx);
    t.rows.push_back(MakeRow("TAPIR", "TAPIR", {96.5, 92.9, 86.1, 36.8}, "tapir+bilinear", "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow("CoTracker", "CoTracker", {92.5, 93.9, 84.5, 66.0}, "cotracker+bilinear", "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("chain-model"), "Scene flow chaining", {kNone, 77.0, kNone, 25.8},
                             "chain-model", "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "Ours", {93.4, 87.8, 75.4, 61.2}, "tracker", "kubric", cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      const std::string id = tr + "+" + first_interp;
      t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, "kubric", cols, s, ctx));
    }
    Add3dRows(t, "kubric", cols, s, ctx);
    t.notes.push_back("3D methods are scored on their predictions projected into the original camera.");
    tables.push_back(t);
  }

  // Scene flow.
  {
    const std::vector<ColumnSource> cols = {{{"EPE3D", "EPE3D (m)", false}, "sceneflow"},
                                            {{"Acc3DS", "Acc3DS"}, "sceneflow"},
                                            {{"Acc3DR", "Acc3DR"}, "sceneflow"}};
    Table t = MakeTable("sceneflow", "Scene flow (FlyingThings3D-like pairs)", "flyingthings", cols, ctx);
    const std::vector<std::pair<std::string, double>> paper = {
        {"PointPWC", 0.0588}, {"PCFPWC", 0.0416}, {"PV-RAFT", 0.0461}, {"FLOT", 0.0520}, {"HCRF-Flow", 0.0488},
        {"HPLFlowNet", 0.0804}, {"FlowNet3D", 0.1136}, {"Ours (8k points)", 0.0509}, {"Ours (60k points)", 0.0399}};
    for (const auto& [name, epe] : paper) {
      t.rows.push_back(MakeRow(name, name, {epe}, "", "flyingthings", cols, s, ctx));
      t.rows.back().harness.assign(cols.size(), Cell::Missing("the paper's number, not re-run by the harness"));
    }
    for (const std::string m : {"nsfp", "fastnsf"}) {
      t.rows.push_back(MakeRow(m == "nsfp" ? "Neural Scene Flow Prior (lt3d)" : "Fast Neural Scene Flow (lt3d)", "", {},
                               m, "flyingthings", cols, s, ctx));
    }
    t.rows.push_back(MakeRow("lt3d tracker, stage 1 (scene flow, cpu model)", "", {}, "tracker-stage1", "flyingthings",
                             cols, s, ctx));
    t.notes.push_back("The neural estimators are fitted per pair with the iteration budget named in reproduce.json; the "
                      "tracker's stage 1 (trained on kubric-like scenes only) takes every pc1 point as a query.");
    tables.push_back(t);
  }

  // TAPVid-3D metrics: on the TAPVid-3D videos per source and overall (the mean of the source
  // means) when the run has them (--suite tapvid3d), else on the synthetic Kubric test videos,
  // and the table says which.
  {
    const auto tv = ctx.num_videos.find("tapvid3d");
    const bool real = tv != ctx.num_videos.end() && tv->second > 0;
    const std::string role = real ? "tapvid3d" : "kubric";
    std::vector<ColumnSource> cols;
    const std::vector<std::string> groups = real ? std::vector<std::string>{"adt", "drivetrack", "pstudio", "overall"}
                                                 : std::vector<std::string>{""};
    for (const auto& g : groups) {
      const std::string family = g.empty() ? "tapvid3d" : "tapvid3d_" + g;
      const std::string suffix = g.empty() ? "" : " " + g;
      cols.push_back({{"average_jaccard", "3D AJ" + suffix}, family});
      cols.push_back({{"average_pts_within_thresh", "APD3D" + suffix}, family});
      cols.push_back({{"occlusion_accuracy", "OA" + suffix}, family});
    }
    Table t = MakeTable("tapvid3d", fmt::format("TAPVid-3D metrics (3D AJ, APD3D, OA; {} scaling)", ctx.tapvid3d_scaling),
                        role, cols, ctx);
    t.reference_label = "published";
    if (!real) {
      t.data += "; TAPVid-3D metrics on these videos, not the TAPVid-3D benchmark videos (lt3d reproduce --suite tapvid3d)";
    } else {
      t.notes.push_back("Per source: the mean over its videos; overall: the mean of the source means (the benchmark's "
                        "number). No interval: the sources are not resampled.");
    }
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "", {}, "tracker", role, cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("chain-model"), "", {}, "chain-model", role, cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      const std::string id = tr + "+" + first_interp;
      t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, role, cols, s, ctx));
    }
    Add3dRows(t, role, cols, s, ctx);
    t.notes.push_back("The official TAPVid-3D protocol (tapnet compute_tapvid3d_metrics): every frame scored, the query "
                      "frame too; thresholds of 1-16 px at the GT depth, from frame 0's intrinsics scaled to a 256-pixel "
                      "short side; with the official median scaling, each video's prediction is scaled by its median GT norm "
                      "over its median predicted norm (points visible in both); --tapvid3d-scaling picks another.");
    AddPublishedRows(t, groups, ctx.published_tapvid3d, real);
    tables.push_back(t);
  }

  // Novel view.
  {
    std::vector<ColumnSource> cols;
    for (int a : {0, 15, 30, 45, 60, 75, 90}) {
      cols.push_back({{fmt::format("delta_avg_{}deg", a), fmt::format("{}°", a)}, "novelview"});
    }
    cols = WithMotionSplit(std::move(cols), "3D ");
    Table t = MakeTable("novelview", "Novel view: 2D δavg with the camera rotated about the world z-axis", "kubric",
                        cols, ctx);
    t.rows.push_back(MakeRow("CoTracker, lifted", "CoTracker", {93.8, 87.1, 81.2, 74.4, 65.4, 52.4, 43.8},
                             "cotracker+bilinear", "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "Ours", {87.8, 87.5, 86.3, 84.0, 79.2, 68.6, 62.5}, "tracker",
                             "kubric", cols, s, ctx));
    for (const auto& tr : ctx.trackers_2d) {
      const std::string id = tr + "+" + first_interp;
      t.rows.push_back(MakeRow(MethodLabel(id), "", {}, id, "kubric", cols, s, ctx));
    }
    Add3dRows(t, "kubric", cols, s, ctx);
    t.notes.push_back("The 3D columns are the seed3d δ in the world frame (one value per method, not per angle).");
    t.notes.push_back(kMotionNote);
    tables.push_back(t);
  }

  // Ablations of the tracker.
  {
    const std::vector<ColumnSource> cols = WithMotionSplit({{{"occlusion_accuracy", "OA"}, "tapvid2d"},
                                                            {{"average_pts_within_thresh", "2D δ"}, "tapvid2d"},
                                                            {{"delta_avg_occluded_2d", "2D δ occ"}, "tapvid2d_occluded"},
                                                            {{"delta_avg", "3D δ"}, "seed3d"},
                                                            {{"delta_avg_occluded", "3D δ occ"}, "seed3d"}},
                                                           "3D ");
    Table t = MakeTable("ablations", "Ablations of the tracker", "kubric", cols, ctx);
    // The paper's switches on the network alone: every lt3d row of this block runs without lt3d's
    // 2D-flow cue (the paper has none), so the first row is the full model's weights without it
    // (tracker-no-flow-cue) and each ablation compares with it.
    const std::vector<std::tuple<std::string, std::string, std::string, Values>> rows = {
        {"multiple appearances + motion prior", "multiple appearances + motion prior (network alone, no flow cue)",
         "tracker-no-flow-cue", {93.4, 87.0, 60.8, 73.1, 44.0}},
        {"multiple appearances, no motion prior", "multiple appearances, no motion prior (network alone)",
         "tracker-no-motion-prior", {92.9, 86.0, 57.9, 71.6, 40.5}},
        {"single appearance", "single appearance (network alone)", "tracker-single-appearance", {91.3, 83.5, 52.7, 61.6, 29.8}},
        {"without smoothness loss", "without smoothness loss (network alone)", "tracker-no-smoothness",
         {92.4, 83.0, 55.3, 55.3, 30.0}},
        {"with rigidity + isometry losses", "with rigidity + isometry losses (network alone: lt3d's full model)",
         "tracker-no-flow-cue", {93.4, 86.8, 60.9, 73.1, 44.4}}};
    for (const auto& [paper, label, id, values] : rows) t.rows.push_back(MakeRow(label, paper, values, id, "kubric", cols, s, ctx));
    // lt3d's own additions (models/cpu/README.md): the paper has no such rows.
    t.rows.push_back(MakeRow("the shipped tracker: the full model with lt3d's 2D-flow cue", "", {}, "tracker", "kubric", cols, s, ctx));
    t.rows.push_back(MakeRow("without the static gate (lt3d's addition; the paper's design, so no flow cue either)", "", {},
                             "tracker-no-static-gate", "kubric", cols, s, ctx));
    for (const auto& m : ctx.methods_3d) {
      if (m == "static") t.rows.push_back(MakeRow(MethodLabel(m), "", {}, m, "kubric", cols, s, ctx));
    }
    t.notes.push_back(kMotionNote);
    tables.push_back(t);
  }

  // Selective decoding (the tracker's benchmark; bench/tracker_bench.cc).
  {
    const std::vector<ColumnSource> cols = {{{"compression_ratio_level1", "CR level 1", false}, "tracker_bench"},
                                            {{"compression_ratio_level2", "CR level 2", false}, "tracker_bench"}};
    Table t = MakeTable("selective", "Selective decoding: points before / after pruning", "kubric", cols, ctx);
    t.rows.push_back(MakeRow("Ours (PointOdyssey, GPU)", "Ours", {13.99, 9.29}, "", "kubric", cols, s, ctx));
    t.rows.back().harness.assign(cols.size(), Cell::Missing("the paper's number (37 GB -> 17 GB, 1.7x faster training)"));
    t.rows.push_back(MakeRow(MethodLabel("tracker"), "", {}, "tracker", "kubric", cols, s, ctx));
    tables.push_back(t);
  }
  return tables;
}

}  // namespace lt3d::reports
