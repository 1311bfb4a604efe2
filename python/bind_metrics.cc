// lt3d.tapvid, lt3d.tapvid3d and lt3d.metrics: the metric kernels of metrics/ behind the official
// evaluators' signatures (tapnet evaluation_datasets.compute_tapvid_metrics and
// tapvid3d/evaluation/metrics.compute_tapvid3d_metrics: argument names, defaults, axis orders,
// result keys and result shapes), and the seed paper's 3D metrics, PointOdyssey's pips2 protocol
// and scene flow with the golden vectors' argument names.
#include "python/bind_metrics.h"

#include <algorithm>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "metrics/pointodyssey.h"
#include "metrics/sceneflow.h"
#include "metrics/seed3d.h"
#include "metrics/tapvid.h"
#include "metrics/tapvid3d.h"
#include "python/array_args.h"

namespace lt3d::python {

namespace {

using metrics::kNumThresholds;
using metrics::kThresholds;
using metrics::TapvidResult;

// The official result dict: keys in the reference's insertion order, each an array of `shape`
// holding the results in row-major order.
py::dict TapvidDict(const std::vector<TapvidResult>& results, const std::vector<py::ssize_t>& shape) {
  auto column = [&](auto get) {
    std::vector<double> values;
    values.reserve(results.size());
    for (const TapvidResult& r : results) values.push_back(get(r));
    return ToArray(values, shape);
  };
  // The per-threshold keys, made once (and never released, so that no destructor runs after the
  // interpreter's end).
  static const auto* threshold_keys = [] {
    auto* keys = new std::vector<std::pair<py::str, py::str>>;
    for (int k = 0; k < kNumThresholds; ++k) {
      keys->emplace_back(py::str(fmt::format("pts_within_{}", kThresholds[k])),
                         py::str(fmt::format("jaccard_{}", kThresholds[k])));
    }
    return keys;
  }();
  py::dict out;
  out["occlusion_accuracy"] = column([](const TapvidResult& r) { return r.occlusion_accuracy; });
  for (int k = 0; k < kNumThresholds; ++k) {
    out[(*threshold_keys)[k].first] =
        column([k](const TapvidResult& r) { return r.pts_within[k]; });
    out[(*threshold_keys)[k].second] = column([k](const TapvidResult& r) { return r.jaccard[k]; });
  }
  out["average_jaccard"] = column([](const TapvidResult& r) { return r.average_jaccard; });
  out["average_pts_within_thresh"] =
      column([](const TapvidResult& r) { return r.average_pts_within_thresh; });
  return out;
}

py::dict MetricDict(const metrics::MetricMap& values) {
  py::dict out;
  for (const auto& [name, value] : values) out[py::str(name)] = value;
  return out;
}

// The column 0 (frame t) of query points [..., 3] as rounded frame indices.
std::vector<int32_t> QueryFrames(const py::array& query_points, const char* arg, int64_t num_frames) {
  py::array t = query_points[py::make_tuple(py::ellipsis(), 0)];
  return ReadFrameIndices(t, arg, num_frames);
}

// ---- TAP-Vid 2D --------------------------------------------------------------------------------

template <typename Real>
std::vector<TapvidResult> Tapvid2dBatch(const py::array& gt_tracks,
                                        const py::array& pred_tracks,
                                        const py::array_t<uint8_t, py::array::c_style>& gt_occluded,
                                        const py::array_t<uint8_t, py::array::c_style>& pred_occluded,
                                        const std::vector<int32_t>& query_frame,
                                        int64_t b,
                                        int64_t n,
                                        int64_t t,
                                        QueryMode mode,
                                        bool trackwise,
                                        int threads) {
  const auto gt = ReadReal<Real>(gt_tracks, "gt_tracks");
  const auto pred = ReadReal<Real>(pred_tracks, "pred_tracks");
  std::vector<TapvidResult> out;
  RunReleased(threads, [&] {
    for (int64_t v = 0; v < b; ++v) {
      metrics::Tapvid2dInput<Real> in;
      in.num_tracks = static_cast<int>(n);
      in.num_frames = static_cast<int>(t);
      in.gt_uv = gt.data() + v * n * t * 2;
      in.pred_uv = pred.data() + v * n * t * 2;
      in.gt_occluded = gt_occluded.data() + v * n * t;
      in.pred_occluded = pred_occluded.data() + v * n * t;
      in.query_frame = query_frame.data() + v * n;
      if (trackwise) {
        const auto tracks = metrics::ComputeTapvid2dTrackwise(in, mode);
        out.insert(out.end(), tracks.begin(), tracks.end());
      } else {
        out.push_back(metrics::ComputeTapvid2d(in, mode));
      }
    }
  });
  return out;
}

py::dict ComputeTapvidMetrics(py::handle query_points,
                              py::handle gt_occluded,
                              py::handle gt_tracks,
                              py::handle pred_occluded,
                              py::handle pred_tracks,
                              const std::string& query_mode,
                              bool get_trackwise_metrics,
                              int threads) {
  ShapeChecker shapes;
  const py::array queries = shapes.Check(query_points, "query_points", {"b", "n", 3});
  const py::array gt_occ = shapes.Check(gt_occluded, "gt_occluded", {"b", "n", "t"});
  const py::array gt = shapes.Check(gt_tracks, "gt_tracks", {"b", "n", "t", 2});
  const py::array pred_occ = shapes.Check(pred_occluded, "pred_occluded", {"b", "n", "t"});
  const py::array pred = shapes.Check(pred_tracks, "pred_tracks", {"b", "n", "t", 2});
  RequireReal(gt, "gt_tracks");
  RequireReal(pred, "pred_tracks");
  if (query_mode != "first" && query_mode != "strided") {
    throw py::value_error(
        fmt::format("query_mode: 'Unknown query mode {}', expected 'first' or 'strided'", query_mode));
  }
  const QueryMode mode = metrics::ParseQueryMode(query_mode);
  const int64_t b = shapes.Size("b"), n = shapes.Size("n"), t = shapes.Size("t");
  const auto gt_flags = ReadFlags(gt_occ, "gt_occluded");
  const auto pred_flags = ReadFlags(pred_occ, "pred_occluded");
  const std::vector<int32_t> query_frame = QueryFrames(queries, "query_points", t);
  const bool use_double = IsDouble(gt) || IsDouble(pred);
  const auto results =
      use_double ? Tapvid2dBatch<double>(gt, pred, gt_flags, pred_flags, query_frame, b, n, t, mode,
                                         get_trackwise_metrics, threads)
                 : Tapvid2dBatch<float>(gt, pred, gt_flags, pred_flags, query_frame, b, n, t, mode,
                                        get_trackwise_metrics, threads);
  return TapvidDict(results, get_trackwise_metrics ? std::vector<py::ssize_t>{b, n}
                                                   : std::vector<py::ssize_t>{b});
}

// ---- TAPVid-3D ---------------------------------------------------------------------------------

// The axis names of `order` ("n t", "t n", "b n t", "b t n", or any permutation of them).
std::vector<std::string> ParseOrder(const std::string& order) {
  std::vector<std::string> names;
  std::string name;
  for (char c : order + " ") {
    if (c == ' ') {
      if (!name.empty()) names.push_back(name);
      name.clear();
    } else {
      name += c;
    }
  }
  std::vector<std::string> sorted = names;
  std::sort(sorted.begin(), sorted.end());
  if (sorted != std::vector<std::string>{"n", "t"} &&
      sorted != std::vector<std::string>{"b", "n", "t"}) {
    throw py::value_error(fmt::format(
        "order: '{}' found, expected the axes n and t, optionally b, e.g. 'n t', 't n', 'b n t' or "
        "'b t n'",
        order));
  }
  return names;
}

// Axis permutation taking `names` to `canonical`.
std::vector<int> Permutation(const std::vector<std::string>& names,
                             const std::vector<std::string>& canonical,
                             int extra_axes) {
  std::vector<int> axes;
  for (const std::string& c : canonical) {
    axes.push_back(static_cast<int>(std::find(names.begin(), names.end(), c) - names.begin()));
  }
  for (int k = 0; k < extra_axes; ++k) axes.push_back(static_cast<int>(names.size()) + k);
  return axes;
}

struct Tapvid3dCall {
  int64_t b = 1, n = 0, t = 0;
  py::array gt, pred;  // (b, n, t, 3) views, float32 or float64
  py::array_t<uint8_t, py::array::c_style> gt_occluded, pred_occluded;  // (b, n, t)
  std::vector<int32_t> query_frame;  // b * n, empty when not given
  std::vector<double> intrinsics;    // b * 4
  metrics::Tapvid3dOptions options;
  bool trackwise;
  int threads = 0;
};

template <typename Real>
std::vector<TapvidResult> Tapvid3dBatch(const Tapvid3dCall& call) {
  const auto gt = ReadReal<Real>(call.gt, "gt_tracks");
  const auto pred = ReadReal<Real>(call.pred, "pred_tracks");
  const int64_t n = call.n, t = call.t;
  const bool neighborhood = call.options.scaling == metrics::Tapvid3dScaling::kLocalNeighborhood;
  std::vector<TapvidResult> out;
  RunReleased(call.threads, [&] {
    for (int64_t v = 0; v < call.b; ++v) {
      metrics::Tapvid3dInput<Real> in;
      in.num_tracks = static_cast<int>(n);
      in.num_frames = static_cast<int>(t);
      in.gt_xyz = gt.data() + v * n * t * 3;
      in.pred_xyz = pred.data() + v * n * t * 3;
      in.gt_occluded = call.gt_occluded.data() + v * n * t;
      in.pred_occluded = call.pred_occluded.data() + v * n * t;
      in.query_frame = call.query_frame.empty() ? nullptr : call.query_frame.data() + v * n;
      in.fx = call.intrinsics[4 * v];
      in.fy = call.intrinsics[4 * v + 1];
      if (call.trackwise || neighborhood) {
        const auto tracks = metrics::ComputeTapvid3dTrackwise(in, call.options);
        if (call.trackwise) {
          out.insert(out.end(), tracks.begin(), tracks.end());
        } else {
          // The reference sums the weighted neighbourhood points of every track: the sum of the
          // tracks' weighted counts.
          metrics::TapvidCounts total;
          for (const TapvidResult& r : tracks) total += r.counts;
          out.push_back(TapvidResult::FromCounts(total));
        }
      } else {
        out.push_back(metrics::ComputeTapvid3d(in, call.options));
      }
    }
  });
  return out;
}

py::dict ComputeTapvid3dMetrics(py::handle gt_occluded,
                                py::handle gt_tracks,
                                py::handle pred_occluded,
                                py::handle pred_tracks,
                                py::handle intrinsics_params,
                                bool get_trackwise_metrics,
                                const std::string& scaling,
                                py::handle query_points,
                                bool use_fixed_metric_threshold,
                                py::handle local_neighborhood_thresh,
                                const std::string& order,
                                int threads) {
  const std::vector<std::string> names = ParseOrder(order);
  const bool batched = names.size() == 3;
  Tapvid3dCall call;
  call.options.scaling = metrics::ParseTapvid3dScaling(scaling);
  call.options.use_fixed_metric_threshold = use_fixed_metric_threshold;
  const bool neighborhood = call.options.scaling == metrics::Tapvid3dScaling::kLocalNeighborhood;
  if (neighborhood && batched) {
    throw py::value_error(fmt::format(
        "order: '{}' found, but scaling 'local_neighborhood' takes one video ('n t' or 't n')",
        order));
  }
  if (neighborhood) {
    if (local_neighborhood_thresh.is_none()) {
      throw py::value_error("local_neighborhood_thresh: None, but scaling 'local_neighborhood' needs it");
    }
    try {
      call.options.local_neighborhood_thresh_m = local_neighborhood_thresh.cast<double>();
    } catch (const py::cast_error&) {
      throw py::type_error(fmt::format("local_neighborhood_thresh: {} found, expected a number",
                                       py::repr(local_neighborhood_thresh).cast<std::string>()));
    }
  }

  std::vector<Axis> flag_shape;
  for (const std::string& name : names) flag_shape.emplace_back(name.c_str());
  std::vector<Axis> track_shape = flag_shape;
  track_shape.emplace_back(3);
  ShapeChecker shapes;
  if (!batched) shapes.Bind("b", 1);
  const py::array gt_occ = shapes.Check(gt_occluded, "gt_occluded", flag_shape);
  const py::array gt = shapes.Check(gt_tracks, "gt_tracks", track_shape);
  const py::array pred_occ = shapes.Check(pred_occluded, "pred_occluded", flag_shape);
  const py::array pred = shapes.Check(pred_tracks, "pred_tracks", track_shape);
  RequireReal(gt, "gt_tracks");
  RequireReal(pred, "pred_tracks");
  call.b = shapes.Size("b");
  call.n = shapes.Size("n");
  call.t = shapes.Size("t");
  call.trackwise = get_trackwise_metrics;
  call.threads = threads;

  // Intrinsics: [fx, fy, cx, cy], one set for every video or (batched) one per video.
  const py::array intr_array = AsArray(intrinsics_params, "intrinsics_params");
  const py::array intr = batched && intr_array.ndim() == 2
                             ? shapes.Check(intr_array, "intrinsics_params", {"b", 4})
                             : shapes.Check(intr_array, "intrinsics_params", {4});
  // Integer intrinsics are exact in float64 (the reference accepts any numeric array here).
  const char intr_kind = intr.dtype().kind();
  if (intr_kind != 'f' && intr_kind != 'i' && intr_kind != 'u') RequireReal(intr, "intrinsics_params");
  const auto intr_values =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(intr);
  for (int64_t v = 0; v < call.b; ++v) {
    const double* k = intr_values.data() + (intr.ndim() == 2 ? 4 * v : 0);
    call.intrinsics.insert(call.intrinsics.end(), k, k + 4);
  }

  const bool needs_queries = call.options.scaling == metrics::Tapvid3dScaling::kPerTrajectory ||
                             call.options.scaling == metrics::Tapvid3dScaling::kMedianOnQueries ||
                             neighborhood;
  if (!query_points.is_none()) {
    const py::array queries =
        shapes.Check(query_points, "query_points",
                     batched ? std::vector<Axis>{"b", "n", 3} : std::vector<Axis>{"n", 3});
    call.query_frame = QueryFrames(queries, "query_points", call.t);
  } else if (needs_queries) {
    throw py::value_error(fmt::format("query_points: None, but scaling '{}' needs them", scaling));
  }

  const std::vector<std::string> canonical = batched ? std::vector<std::string>{"b", "n", "t"}
                                                     : std::vector<std::string>{"n", "t"};
  const std::vector<int> flag_axes = Permutation(names, canonical, 0);
  const std::vector<int> track_axes = Permutation(names, canonical, 1);
  call.gt = Transposed(gt, track_axes);
  call.pred = Transposed(pred, track_axes);
  call.gt_occluded = ReadFlags(Transposed(gt_occ, flag_axes), "gt_occluded");
  call.pred_occluded = ReadFlags(Transposed(pred_occ, flag_axes), "pred_occluded");

  const bool use_double = IsDouble(gt) || IsDouble(pred);
  const auto results = use_double ? Tapvid3dBatch<double>(call) : Tapvid3dBatch<float>(call);
  // Result shapes of the reference: (b,) or (b, n); local_neighborhood has no batch axis.
  std::vector<py::ssize_t> shape;
  if (neighborhood) {
    if (get_trackwise_metrics) shape = {call.n};
  } else {
    shape = get_trackwise_metrics ? std::vector<py::ssize_t>{call.b, call.n}
                                  : std::vector<py::ssize_t>{call.b};
  }
  return TapvidDict(results, shape);
}

// ---- lt3d.metrics ------------------------------------------------------------------------------

template <typename Real>
metrics::Seed3dResult Seed3dWith(const py::array& gt_tracks,
                                 const py::array& pred_tracks,
                                 const py::array_t<uint8_t, py::array::c_style>& gt_occluded,
                                 const py::array_t<uint8_t, py::array::c_style>& pred_occluded,
                                 const py::array_t<uint8_t, py::array::c_style>* valid,
                                 const std::vector<int32_t>& query_frame,
                                 int64_t n,
                                 int64_t t,
                                 const metrics::Seed3dOptions& options,
                                 int threads) {
  const auto gt = ReadReal<Real>(gt_tracks, "gt_tracks");
  const auto pred = ReadReal<Real>(pred_tracks, "pred_tracks");
  metrics::Seed3dInput<Real> in;
  in.num_tracks = static_cast<int>(n);
  in.num_frames = static_cast<int>(t);
  in.gt_xyz = gt.data();
  in.pred_xyz = pred.data();
  in.gt_occluded = gt_occluded.data();
  in.pred_occluded = pred_occluded.data();
  in.valid = valid ? valid->data() : nullptr;
  in.query_frame = query_frame.data();
  metrics::Seed3dResult result;
  RunReleased(threads, [&] { result = metrics::ComputeSeed3d(in, options); });
  return result;
}

py::dict Seed3d(py::handle gt_tracks,
                py::handle pred_tracks,
                py::handle gt_occluded,
                py::handle pred_occluded,
                py::handle query_frames,
                py::handle valid,
                const std::string& query_mode,
                double survival_threshold_m,
                int threads) {
  ShapeChecker shapes;
  const py::array gt = shapes.Check(gt_tracks, "gt_tracks", {"n", "t", 3});
  const py::array pred = shapes.Check(pred_tracks, "pred_tracks", {"n", "t", 3});
  const py::array gt_occ = shapes.Check(gt_occluded, "gt_occluded", {"n", "t"});
  const py::array pred_occ = shapes.Check(pred_occluded, "pred_occluded", {"n", "t"});
  const py::array queries = shapes.Check(query_frames, "query_frames", {"n"});
  RequireReal(gt, "gt_tracks");
  RequireReal(pred, "pred_tracks");
  const int64_t n = shapes.Size("n"), t = shapes.Size("t");
  std::optional<py::array_t<uint8_t, py::array::c_style>> valid_flags;
  if (!valid.is_none()) valid_flags = ReadFlags(shapes.Check(valid, "valid", {"n", "t"}), "valid");
  metrics::Seed3dOptions options;
  options.query_mode = metrics::ParseQueryMode(query_mode);
  options.survival_threshold_m = survival_threshold_m;
  options.Validate();
  const auto gt_flags = ReadFlags(gt_occ, "gt_occluded");
  const auto pred_flags = ReadFlags(pred_occ, "pred_occluded");
  const std::vector<int32_t> query_frame = ReadFrameIndices(queries, "query_frames", t);
  const auto* valid_ptr = valid_flags ? &*valid_flags : nullptr;
  const metrics::Seed3dResult result =
      IsDouble(gt) || IsDouble(pred)
          ? Seed3dWith<double>(gt, pred, gt_flags, pred_flags, valid_ptr, query_frame, n, t, options,
                               threads)
          : Seed3dWith<float>(gt, pred, gt_flags, pred_flags, valid_ptr, query_frame, n, t, options,
                              threads);
  return MetricDict(result.Values());
}

template <typename Real>
metrics::Pips2Result Pips2With(const py::array& gt_frame_major,
                               const py::array& pred_frame_major,
                               const py::array_t<uint8_t, py::array::c_style>& valid,
                               int64_t s,
                               int64_t n,
                               const metrics::Pips2Options& options) {
  // The kernel reads track-major arrays: (S, N, 2) -> (N, S, 2).
  const auto gt = ReadReal<Real>(Transposed(gt_frame_major, {1, 0, 2}), "gt_tracks");
  const auto pred = ReadReal<Real>(Transposed(pred_frame_major, {1, 0, 2}), "pred_tracks");
  metrics::Pips2Input<Real> in;
  in.num_tracks = static_cast<int>(n);
  in.num_frames = static_cast<int>(s);
  in.gt_uv = gt.data();
  in.pred_uv = pred.data();
  in.valid = valid.data();
  metrics::Pips2Result result;
  RunReleased(0, [&] { result = metrics::ComputePips2(in, options); });
  return result;
}

py::dict PointOdysseyPips2(py::handle gt_tracks,
                           py::handle pred_tracks,
                           py::handle valids,
                           int width,
                           int height,
                           double survival_threshold_px) {
  ShapeChecker shapes;
  const py::array gt = shapes.Check(gt_tracks, "gt_tracks", {"s", "n", 2});
  const py::array pred = shapes.Check(pred_tracks, "pred_tracks", {"s", "n", 2});
  const py::array valid = shapes.Check(valids, "valids", {"s", "n"});
  RequireReal(gt, "gt_tracks");
  RequireReal(pred, "pred_tracks");
  metrics::Pips2Options options;
  options.width = width;
  options.height = height;
  options.survival_threshold_px = survival_threshold_px;
  options.Validate();
  const auto valid_flags = ReadFlags(Transposed(valid, {1, 0}), "valids");
  const int64_t s = shapes.Size("s"), n = shapes.Size("n");
  const metrics::Pips2Result result =
      IsDouble(gt) || IsDouble(pred) ? Pips2With<double>(gt, pred, valid_flags, s, n, options)
                                     : Pips2With<float>(gt, pred, valid_flags, s, n, options);
  return MetricDict(result.Values());
}

template <typename Real>
metrics::SceneFlowResult SceneFlowWith(const py::array& pc1_array,
                                       const py::array& gt_array,
                                       const py::array& pred_array,
                                       int64_t n,
                                       const metrics::SceneFlowOptions& options) {
  const auto pc1 = ReadReal<Real>(pc1_array, "pc1");
  const auto gt = ReadReal<Real>(gt_array, "sf_gt");
  const auto pred = ReadReal<Real>(pred_array, "sf_pred");
  metrics::SceneFlowInput<Real> in;
  in.num_points = static_cast<int>(n);
  in.pc1 = pc1.data();
  in.flow_gt = gt.data();
  in.flow_pred = pred.data();
  metrics::SceneFlowResult result;
  RunReleased(0, [&] { result = metrics::ComputeSceneFlow(in, options); });
  return result;
}

py::dict SceneFlow(py::handle pc1, py::handle sf_gt, py::handle sf_pred, double focal, double cx,
                   double cy) {
  ShapeChecker shapes;
  const py::array p = shapes.Check(pc1, "pc1", {"n", 3});
  const py::array g = shapes.Check(sf_gt, "sf_gt", {"n", 3});
  const py::array f = shapes.Check(sf_pred, "sf_pred", {"n", 3});
  RequireReal(p, "pc1");
  RequireReal(g, "sf_gt");
  RequireReal(f, "sf_pred");
  metrics::SceneFlowOptions options;
  options.focal = focal;
  options.cx = cx;
  options.cy = cy;
  options.Validate();
  const int64_t n = shapes.Size("n");
  const metrics::SceneFlowResult result =
      IsDouble(p) || IsDouble(g) || IsDouble(f) ? SceneFlowWith<double>(p, g, f, n, options)
                                                : SceneFlowWith<float>(p, g, f, n, options);
  return MetricDict(result.Values());
}

}  // namespace

void BindMetrics(py::module_& m) {
  py::module_ tapvid = m.def_submodule("_tapvid", "TAP-Vid 2D metrics (lt3d.tapvid)");
  tapvid.def("compute_tapvid_metrics", &ComputeTapvidMetrics, py::arg("query_points"),
             py::arg("gt_occluded"), py::arg("gt_tracks"), py::arg("pred_occluded"),
             py::arg("pred_tracks"), py::arg("query_mode"), py::arg("get_trackwise_metrics"),
             py::arg("threads"));

  py::module_ tapvid3d = m.def_submodule("_tapvid3d", "TAPVid-3D metrics (lt3d.tapvid3d)");
  tapvid3d.def("compute_tapvid3d_metrics", &ComputeTapvid3dMetrics, py::arg("gt_occluded"),
               py::arg("gt_tracks"), py::arg("pred_occluded"), py::arg("pred_tracks"),
               py::arg("intrinsics_params"), py::arg("get_trackwise_metrics"),
               py::arg("scaling"), py::arg("query_points"),
               py::arg("use_fixed_metric_threshold"),
               py::arg("local_neighborhood_thresh"), py::arg("order"), py::arg("threads"));

  py::module_ metrics = m.def_submodule("_metrics", "lt3d.metrics");
  metrics.def("seed3d", &Seed3d, py::arg("gt_tracks"), py::arg("pred_tracks"),
              py::arg("gt_occluded"), py::arg("pred_occluded"), py::arg("query_frames"),
              py::arg("valid"), py::arg("query_mode"),
              py::arg("survival_threshold_m"), py::arg("threads"));
  metrics.def("pointodyssey_pips2", &PointOdysseyPips2, py::arg("gt_tracks"),
              py::arg("pred_tracks"), py::arg("valids"), py::arg("width"),
              py::arg("height"), py::arg("survival_threshold_px"));
  metrics.def("sceneflow", &SceneFlow, py::arg("pc1"), py::arg("sf_gt"), py::arg("sf_pred"),
              py::arg("focal"), py::arg("cx"), py::arg("cy"));
}

}  // namespace lt3d::python
