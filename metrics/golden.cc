#include "metrics/golden.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "metrics/common.h"
#include "metrics/pointodyssey.h"
#include "metrics/sceneflow.h"
#include "metrics/seed3d.h"
#include "metrics/tapvid.h"
#include "metrics/tapvid3d.h"

namespace lt3d::metrics {

namespace {

using nlohmann::json;

// A case's inputs do not fit its kind; reported as that case's failure.
struct CaseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Flattens a nested array of numbers or booleans, checking it has the expected shape (-1 = any).
std::vector<double> Flatten(const json& inputs,
                            const char* name,
                            const std::vector<int>& shape,
                            std::vector<int>* actual_shape = nullptr) {
  if (!inputs.contains(name)) throw CaseError(fmt::format("input '{}' missing", name));
  std::vector<double> out;
  std::vector<int> dims;
  std::function<void(const json&, size_t)> walk = [&](const json& node, size_t depth) {
    if (depth == shape.size()) {
      if (node.is_boolean()) {
        out.push_back(node.get<bool>() ? 1.0 : 0.0);
      } else if (node.is_number()) {
        out.push_back(node.get<double>());
      } else if (node.is_null()) {
        out.push_back(NaN());
      } else {
        throw CaseError(fmt::format("input '{}' holds a non-number", name));
      }
      return;
    }
    if (!node.is_array())
      throw CaseError(fmt::format("input '{}' has fewer than {} axes", name, shape.size()));
    const int size = static_cast<int>(node.size());
    if (dims.size() <= depth) {
      dims.push_back(size);
    } else if (dims[depth] != size) {
      throw CaseError(fmt::format("input '{}' is ragged on axis {}", name, depth));
    }
    if (shape[depth] >= 0 && shape[depth] != size) {
      throw CaseError(fmt::format(
          "input '{}' axis {} has {} entries, expected {}", name, depth, size, shape[depth]));
    }
    for (const json& child : node) walk(child, depth + 1);
  };
  walk(inputs.at(name), 0);
  // Empty leading axes leave inner dimensions unknown: call them 0.
  dims.resize(shape.size(), 0);
  if (actual_shape) *actual_shape = dims;
  return out;
}

std::vector<uint8_t> ToFlags(const std::vector<double>& values) {
  std::vector<uint8_t> out(values.size());
  for (size_t k = 0; k < values.size(); ++k) out[k] = values[k] != 0;
  return out;
}

std::vector<int32_t> QueryFramesFromPoints(const std::vector<double>& points) {
  std::vector<int32_t> out(points.size() / 3);
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<int32_t>(std::lround(points[3 * i]));
  return out;
}

std::string StringParam(const json& c, const char* name) {
  if (!c.contains(name) || !c.at(name).is_string())
    throw CaseError(fmt::format("parameter '{}' missing", name));
  return c.at(name).get<std::string>();
}

double NumberParam(const json& c, const char* name) {
  if (!c.contains(name) || !c.at(name).is_number())
    throw CaseError(fmt::format("parameter '{}' missing", name));
  return c.at(name).get<double>();
}

struct Computed {
  MetricMap values;
  std::map<std::string, std::vector<double>> trackwise;
};

// The inputs shared by the two TAP-Vid kinds, track-major.
struct TapvidArrays {
  int n = 0, T = 0;
  std::vector<int32_t> query_frame;
  std::vector<uint8_t> gt_occluded, pred_occluded;
  std::vector<double> gt_tracks, pred_tracks;
};

TapvidArrays ReadTapvid(const json& in, int dims) {
  TapvidArrays a;
  std::vector<int> shape;
  a.gt_tracks = Flatten(in, "gt_tracks", {-1, -1, dims}, &shape);
  a.n = shape[0];
  a.T = shape[1];
  a.pred_tracks = Flatten(in, "pred_tracks", {a.n, a.T, dims});
  a.gt_occluded = ToFlags(Flatten(in, "gt_occluded", {a.n, a.T}));
  a.pred_occluded = ToFlags(Flatten(in, "pred_occluded", {a.n, a.T}));
  a.query_frame = QueryFramesFromPoints(Flatten(in, "query_points", {a.n, 3}));
  for (int32_t q : a.query_frame) {
    if (q < 0 || q >= a.T) throw CaseError(fmt::format("query frame {} outside [0, {})", q, a.T));
  }
  return a;
}

Computed RunTapvid2d(const json& c, bool trackwise) {
  const QueryMode mode = ParseQueryMode(StringParam(c, "query_mode"));
  const TapvidArrays a = ReadTapvid(c.at("inputs"), 2);
  Tapvid2dInput<double> in;
  in.num_tracks = a.n;
  in.num_frames = a.T;
  in.gt_uv = a.gt_tracks.data();
  in.pred_uv = a.pred_tracks.data();
  in.gt_occluded = a.gt_occluded.data();
  in.pred_occluded = a.pred_occluded.data();
  in.query_frame = a.query_frame.data();
  Computed out;
  out.values = ComputeTapvid2d(in, mode).Values();
  if (trackwise) out.trackwise = TrackwiseValues(ComputeTapvid2dTrackwise(in, mode));
  return out;
}

Computed RunTapvid3d(const json& c, bool trackwise) {
  Tapvid3dOptions options;
  options.scaling = ParseTapvid3dScaling(StringParam(c, "scaling"));
  if (c.contains("use_fixed_metric_threshold")) {
    options.use_fixed_metric_threshold = c.at("use_fixed_metric_threshold").get<bool>();
  }
  if (c.contains("order") && StringParam(c, "order") != "n t") {
    throw CaseError(fmt::format("order '{}' not supported (only 'n t')", StringParam(c, "order")));
  }
  const json& inputs = c.at("inputs");
  const TapvidArrays a = ReadTapvid(inputs, 3);
  const std::vector<double> intrinsics = Flatten(inputs, "intrinsics_fx_fy_cx_cy", {4});
  Tapvid3dInput<double> in;
  in.num_tracks = a.n;
  in.num_frames = a.T;
  in.gt_xyz = a.gt_tracks.data();
  in.pred_xyz = a.pred_tracks.data();
  in.gt_occluded = a.gt_occluded.data();
  in.pred_occluded = a.pred_occluded.data();
  in.query_frame = a.query_frame.data();
  in.fx = intrinsics[0];
  in.fy = intrinsics[1];
  Computed out;
  if (options.scaling != Tapvid3dScaling::kLocalNeighborhood) {
    out.values = ComputeTapvid3d(in, options).Values();
  }
  if (trackwise) out.trackwise = TrackwiseValues(ComputeTapvid3dTrackwise(in, options));
  return out;
}

Computed RunSeed3d(const json& c) {
  Seed3dOptions options;
  options.query_mode = ParseQueryMode(StringParam(c, "query_mode"));
  options.survival_threshold_m = NumberParam(c, "survival_threshold_m");
  const json& inputs = c.at("inputs");
  std::vector<int> shape;
  const std::vector<double> gt = Flatten(inputs, "gt_tracks", {-1, -1, 3}, &shape);
  const int n = shape[0], T = shape[1];
  const std::vector<double> pred = Flatten(inputs, "pred_tracks", {n, T, 3});
  const std::vector<uint8_t> gt_occluded = ToFlags(Flatten(inputs, "gt_occluded", {n, T}));
  const std::vector<uint8_t> pred_occluded = ToFlags(Flatten(inputs, "pred_occluded", {n, T}));
  const std::vector<uint8_t> valid = ToFlags(Flatten(inputs, "valid", {n, T}));
  std::vector<int32_t> query_frame;
  for (double q : Flatten(inputs, "query_frames", {n}))
    query_frame.push_back(static_cast<int32_t>(std::lround(q)));
  Seed3dInput<double> in;
  in.num_tracks = n;
  in.num_frames = T;
  in.gt_xyz = gt.data();
  in.pred_xyz = pred.data();
  in.gt_occluded = gt_occluded.data();
  in.pred_occluded = pred_occluded.data();
  in.valid = valid.data();
  in.query_frame = query_frame.data();
  return {ComputeSeed3d(in, options).Values(), {}};
}

// [S][N][k] -> [N][S][k].
std::vector<double> ToTrackMajor(const std::vector<double>& frame_major, int S, int N, int k) {
  std::vector<double> out(frame_major.size());
  for (int t = 0; t < S; ++t) {
    for (int i = 0; i < N; ++i) {
      for (int d = 0; d < k; ++d) {
        out[(static_cast<size_t>(i) * S + t) * k + d] =
            frame_major[(static_cast<size_t>(t) * N + i) * k + d];
      }
    }
  }
  return out;
}

Computed RunPips2(const json& c) {
  Pips2Options options;
  options.width = static_cast<int>(NumberParam(c, "width"));
  options.height = static_cast<int>(NumberParam(c, "height"));
  const json& inputs = c.at("inputs");
  std::vector<int> shape;
  const std::vector<double> gt = Flatten(inputs, "gt_tracks", {-1, -1, 2}, &shape);
  const int S = shape[0], N = shape[1];
  const std::vector<double> pred = Flatten(inputs, "pred_tracks", {S, N, 2});
  const std::vector<double> valids = Flatten(inputs, "valids", {S, N});
  const std::vector<double> gt_tm = ToTrackMajor(gt, S, N, 2);
  const std::vector<double> pred_tm = ToTrackMajor(pred, S, N, 2);
  const std::vector<uint8_t> valid_tm = ToFlags(ToTrackMajor(valids, S, N, 1));
  Pips2Input<double> in;
  in.num_tracks = N;
  in.num_frames = S;
  in.gt_uv = gt_tm.data();
  in.pred_uv = pred_tm.data();
  in.valid = valid_tm.data();
  return {ComputePips2(in, options).Values(), {}};
}

Computed RunSceneFlow(const json& c) {
  SceneFlowOptions options;
  options.focal = NumberParam(c, "focal");
  options.cx = NumberParam(c, "cx");
  options.cy = NumberParam(c, "cy");
  const json& inputs = c.at("inputs");
  std::vector<int> shape;
  const std::vector<double> pc1 = Flatten(inputs, "pc1", {-1, 3}, &shape);
  const int n = shape[0];
  const std::vector<double> flow_gt = Flatten(inputs, "sf_gt", {n, 3});
  const std::vector<double> flow_pred = Flatten(inputs, "sf_pred", {n, 3});
  SceneFlowInput<double> in;
  in.num_points = n;
  in.pc1 = pc1.data();
  in.flow_gt = flow_gt.data();
  in.flow_pred = flow_pred.data();
  return {ComputeSceneFlow(in, options).Values(), {}};
}

double ExpectedValue(const json& value) {
  if (value.is_null()) return NaN();
  if (!value.is_number()) throw CaseError("expected value is neither a number nor null");
  return value.get<double>();
}

bool Matches(double expected, double actual, double tolerance) {
  if (std::isnan(expected) || std::isnan(actual)) return std::isnan(expected) && std::isnan(actual);
  return std::abs(expected - actual) <= tolerance;
}

GoldenCaseReport RunCase(const json& c, int index, double tolerance) {
  GoldenCaseReport report;
  report.index = index;
  report.kind =
      c.contains("kind") && c.at("kind").is_string() ? c.at("kind").get<std::string>() : "";
  auto fail = [&](const std::string& metric, const std::string& reason) {
    GoldenMismatch m;
    m.case_index = index;
    m.kind = report.kind;
    m.metric = metric;
    m.expected = NaN();
    m.actual = NaN();
    m.reason = reason;
    report.mismatches.push_back(m);
  };
  const bool want_trackwise = c.contains("expected_trackwise");
  Computed computed;
  try {
    if (!c.contains("inputs") || !c.at("inputs").is_object()) throw CaseError("no inputs object");
    if (report.kind == "tapvid2d") {
      computed = RunTapvid2d(c, want_trackwise);
    } else if (report.kind == "tapvid3d") {
      computed = RunTapvid3d(c, want_trackwise);
    } else if (report.kind == "seed3d") {
      computed = RunSeed3d(c);
    } else if (report.kind == "pointodyssey_pips2") {
      computed = RunPips2(c);
    } else if (report.kind == "sceneflow") {
      computed = RunSceneFlow(c);
    } else {
      throw CaseError(fmt::format("unknown kind '{}'", report.kind));
    }
  } catch (const CaseError& e) {
    fail("", e.what());
    return report;
  } catch (const Error& e) {
    fail("", e.what());
    return report;
  } catch (const json::exception& e) {
    fail("", e.what());
    return report;
  }

  auto check =
      [&](const std::string& name, int track, const json& expected_json, const double* actual) {
        ++report.values_checked;
        GoldenMismatch m;
        m.case_index = index;
        m.kind = report.kind;
        m.metric = name;
        m.track = track;
        m.actual = actual ? *actual : NaN();
        try {
          m.expected = ExpectedValue(expected_json);
        } catch (const CaseError& e) {
          m.expected = NaN();
          m.reason = e.what();
          report.mismatches.push_back(m);
          return;
        }
        if (!actual) {
          m.reason = "not computed";
        } else if (Matches(m.expected, m.actual, tolerance)) {
          return;
        }
        report.mismatches.push_back(m);
      };

  if (c.contains("expected")) {
    for (const auto& [name, value] : c.at("expected").items()) {
      auto it = computed.values.find(name);
      check(name, -1, value, it == computed.values.end() ? nullptr : &it->second);
    }
  }
  if (want_trackwise) {
    for (const auto& [name, values] : c.at("expected_trackwise").items()) {
      auto it = computed.trackwise.find(name);
      if (!values.is_array()) {
        fail(name, "expected_trackwise entry is not an array");
        continue;
      }
      for (size_t i = 0; i < values.size(); ++i) {
        const bool have = it != computed.trackwise.end() && i < it->second.size();
        check(name, static_cast<int>(i), values[i], have ? &it->second[i] : nullptr);
      }
      if (it != computed.trackwise.end() && it->second.size() != values.size()) {
        fail(name,
             fmt::format("{} tracks computed, {} expected", it->second.size(), values.size()));
      }
    }
  }
  return report;
}

std::string FormatValue(double v) { return std::isnan(v) ? "null" : fmt::format("{:.10g}", v); }

}  // namespace

std::string GoldenMismatch::ToString() const {
  std::string where = fmt::format("case {} ({})", case_index, kind);
  if (!metric.empty()) where += " " + metric;
  if (track >= 0) where += fmt::format("[track {}]", track);
  if (!reason.empty()) return where + ": " + reason;
  return fmt::format("{}: expected {}, got {} (diff {:.3g})",
                     where,
                     FormatValue(expected),
                     FormatValue(actual),
                     std::abs(expected - actual));
}

int GoldenReport::NumPassed() const {
  int n = 0;
  for (const auto& c : cases) n += c.Passed();
  return n;
}

int GoldenReport::NumFailed() const { return static_cast<int>(cases.size()) - NumPassed(); }

int GoldenReport::NumValuesChecked() const {
  int n = 0;
  for (const auto& c : cases) n += c.values_checked;
  return n;
}

std::string GoldenReport::Summary() const {
  return fmt::format("{} passed, {} failed", NumPassed(), NumFailed());
}

GoldenReport RunGoldenFile(const std::string& path, double tolerance) {
  std::ifstream file(path);
  LT3D_CHECK_INPUT(file.good(), IoError, "{}: cannot open", path);
  json root;
  try {
    root = json::parse(file);
  } catch (const json::exception& e) {
    throw FormatError(fmt::format("{}: not valid JSON ({})", path, e.what()));
  }
  LT3D_CHECK_INPUT(root.is_object() && root.contains("cases") && root.at("cases").is_array(),
                   FormatError,
                   "{}: expected an object with a 'cases' array",
                   path);
  GoldenReport report;
  report.path = path;
  int index = 0;
  for (const json& c : root.at("cases")) {
    LT3D_CHECK_INPUT(c.is_object(), FormatError, "{}: case {} is not an object", path, index);
    report.cases.push_back(RunCase(c, index, tolerance));
    ++index;
  }
  return report;
}

}  // namespace lt3d::metrics
