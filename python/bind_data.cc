// Sequences, tracks, lifting, evaluation and results for Python: thin shells over
// loaders/registry.h (OpenSequence, OpenSceneFlowPairs), lifting/lift.h (LiftTracks),
// reports/evaluate.h (Evaluate), reports/compare.h (FlattenResults), synth/write_format.h,
// loaders/describe.h (DescribeData: `lt3d info`) and data_manifest/manifest.h (`lt3d data`).
//
// Arrays that already sit in memory are returned as read-only numpy views that keep their owner
// alive (a frame's cv::Mat, a TrackSet's vectors, a scene-flow pair's matrices): no copy.
#include "python/bind_data.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/sequence.h"
#include "core/tracks.h"
#include "data_manifest/manifest.h"
#include "lifting/lift.h"
#include "loaders/data_spec.h"
#include "loaders/describe.h"
#include "loaders/registry.h"
#include "metrics/common.h"
#include "python/array_args.h"
#include "reports/compare.h"
#include "reports/evaluate.h"
#include "synth/options.h"
#include "synth/write_format.h"

namespace lt3d::python {

namespace {

using SequencePtr = std::shared_ptr<Sequence>;

py::array ReadOnly(py::array array) {
  array.attr("flags").attr("writeable") = false;
  return array;
}

// A read-only view of the T array of `shape` at `data`, kept alive by `owner`.
template <typename T>
py::array View(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  return ReadOnly(py::array_t<T>(shape, data, owner));
}

// A bool view of a 0/1 uint8 array (numpy's bool is one byte holding 0 or 1).
py::array BoolView(const std::vector<uint8_t>& flags,
                   std::vector<py::ssize_t> shape,
                   py::handle owner) {
  return ReadOnly(py::array(py::dtype("bool"), shape, flags.data(), owner));
}

// A numpy array that owns `values` (moved, not copied).
template <typename T>
py::array OwnedArray(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* held = new std::vector<T>(std::move(values));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, held->data(), owner);
}

py::dtype DtypeOfDepth(int depth) {
  switch (depth) {
    case CV_8U: return py::dtype::of<uint8_t>();
    case CV_16U: return py::dtype::of<uint16_t>();
    case CV_32S: return py::dtype::of<int32_t>();
    case CV_32F: return py::dtype::of<float>();
    case CV_64F: return py::dtype::of<double>();
    default: throw py::type_error(fmt::format("cv::Mat depth {} has no numpy dtype here", depth));
  }
}

// A read-only view of a cv::Mat, sharing its reference-counted data; None when empty.
py::object MatView(const cv::Mat& mat) {
  if (mat.empty()) return py::none();
  auto* held = new cv::Mat(mat);
  py::capsule owner(held, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape = {held->rows, held->cols};
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(held->step[0]),
                                      static_cast<py::ssize_t>(held->step[1])};
  if (held->channels() > 1) {
    shape.push_back(held->channels());
    strides.push_back(static_cast<py::ssize_t>(held->elemSize1()));
  }
  return ReadOnly(py::array(DtypeOfDepth(held->depth()), shape, strides, held->data, owner));
}

py::object JsonToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const auto& item : j) out.append(JsonToPython(item));
      return std::move(out);
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (const auto& [key, value] : j.items()) out[py::str(key)] = JsonToPython(value);
      return std::move(out);
    }
    default: return py::none();
  }
}

int FrameIndex(const Sequence& seq, int t) {
  if (t < 0 || t >= seq.NumFrames()) {
    throw py::index_error(
        fmt::format("{}: frame {} outside [0, {})", seq.name, t, seq.NumFrames()));
  }
  return t;
}

FrameData LoadFrame(const Sequence& seq, int t) {
  FrameIndex(seq, t);
  FrameData frame;
  RunReleased(0, [&] { frame = seq.Frame(t); });
  return frame;
}

py::array Intrinsic3x3(const std::vector<Camera>& cameras) {
  std::vector<double> k;
  k.reserve(cameras.size() * 9);
  for (const Camera& camera : cameras) {
    const Eigen::Matrix3d m = camera.intrinsics.Matrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) k.push_back(m(r, c));
    }
  }
  return OwnedArray(std::move(k), {static_cast<py::ssize_t>(cameras.size()), 3, 3});
}

py::array CamFromWorld4x4(const std::vector<Camera>& cameras) {
  std::vector<double> poses;
  poses.reserve(cameras.size() * 16);
  for (const Camera& camera : cameras) {
    const Eigen::Matrix4d m = camera.cam_from_world.Matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) poses.push_back(m(r, c));
    }
  }
  return OwnedArray(std::move(poses), {static_cast<py::ssize_t>(cameras.size()), 4, 4});
}

// ---- classes -----------------------------------------------------------------------------------

void BindTrackSet(py::module_& m) {
  py::class_<TrackSet, std::shared_ptr<TrackSet>>(
      m, "TrackSet",
      "Point tracks (core/tracks.h): xyz (N,T,3) world frame, metres; uv (N,T,2) OpenCV pixels; "
      "occluded, valid (N,T) bool; query_frame (N,) int32 (-1: never queried); query_xyz (N,3); "
      "query_uv (N,2). Read-only views of the C++ arrays.")
      .def_property_readonly("num_tracks", [](const TrackSet& s) { return s.num_tracks; })
      .def_property_readonly("num_frames", [](const TrackSet& s) { return s.num_frames; })
      .def_property_readonly("xyz", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return View(s.xyz.data(), {s.num_tracks, s.num_frames, 3}, self);
      })
      .def_property_readonly("uv", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return View(s.uv.data(), {s.num_tracks, s.num_frames, 2}, self);
      })
      .def_property_readonly("occluded", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return BoolView(s.occluded, {s.num_tracks, s.num_frames}, self);
      })
      .def_property_readonly("valid", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return BoolView(s.valid, {s.num_tracks, s.num_frames}, self);
      })
      .def_property_readonly("query_frame", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return View(s.query_frame.data(), {s.num_tracks}, self);
      })
      .def_property_readonly("query_xyz", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return View(s.query_xyz.data(), {s.num_tracks, 3}, self);
      })
      .def_property_readonly("query_uv", [](py::object self) {
        const auto& s = self.cast<const TrackSet&>();
        return View(s.query_uv.data(), {s.num_tracks, 2}, self);
      })
      .def("__repr__", [](const TrackSet& s) {
        return fmt::format("<lt3d.TrackSet {} tracks x {} frames>", s.num_tracks, s.num_frames);
      });
}

void BindSequence(py::module_& m) {
  py::class_<Sequence, SequencePtr>(
      m, "Sequence",
      "One video of a loader (core/sequence.h): frames load lazily, one per call; cameras and GT "
      "tracks are in memory.")
      .def("__len__", &Sequence::NumFrames)
      .def_property_readonly("name", [](const Sequence& s) { return s.name; })
      .def_property_readonly("source_format", [](const Sequence& s) { return s.source_format; })
      .def_property_readonly("width", [](const Sequence& s) { return s.width; })
      .def_property_readonly("height", [](const Sequence& s) { return s.height; })
      .def_property_readonly("query_mode",
                             [](const Sequence& s) { return metrics::QueryModeName(s.query_mode); })
      .def("rgb", [](const Sequence& s, int t) { return MatView(LoadFrame(s, t).rgb); },
           py::arg("t"), "Frame t's colours, (H, W, 3) uint8 RGB (None when the format has none).")
      .def("depth", [](const Sequence& s, int t) { return MatView(LoadFrame(s, t).depth); },
           py::arg("t"),
           "Frame t's planar z-depth, (H, W) float32 metres; 0, NaN or inf: no depth.")
      .def("frame",
           [](const Sequence& s, int t) {
             const FrameData frame = LoadFrame(s, t);
             py::dict out;
             out["rgb"] = MatView(frame.rgb);
             out["depth"] = MatView(frame.depth);
             out["mask"] = MatView(frame.mask);
             out["normals"] = MatView(frame.normals);
             return out;
           },
           py::arg("t"),
           "Frame t's images in one load: {'rgb', 'depth', 'mask' (int32 instance ids), "
           "'normals' (float32 world-frame)}; None where the format has none.")
      .def_property_readonly("K", [](const Sequence& s) { return Intrinsic3x3(s.cameras); },
                             "(T, 3, 3) float64 intrinsic matrices, one per frame.")
      .def_property_readonly(
          "cam_from_world", [](const Sequence& s) { return CamFromWorld4x4(s.cameras); },
          "(T, 4, 4) float64 poses: x_in_cam = cam_from_world[t] @ [x_in_world, 1].")
      .def_property_readonly(
          "tracks",
          [](py::object self) -> py::object {
            const auto& s = self.cast<const Sequence&>();
            if (!s.gt) return py::none();
            return py::cast(&*s.gt, py::return_value_policy::reference_internal, self);
          },
          "The GT tracks (a TrackSet), or None when the format has none.")
      .def("__repr__", [](const Sequence& s) {
        return fmt::format("<lt3d.Sequence '{}' ({}), {} frames, {}x{}, {} tracks>", s.name,
                           s.source_format, s.NumFrames(), s.width, s.height,
                           s.gt ? s.gt->num_tracks : 0);
      });

  py::class_<SceneFlowPair, std::shared_ptr<SceneFlowPair>>(
      m, "SceneFlowPair",
      "A scene-flow sample (core/sequence.h): pc1 (N,3) with its flow (N,3), pc2 (M,3), optional "
      "rgb1/rgb2 in [0, 1], valid (N,) bool, K (3,3) or None.")
      .def_property_readonly("name", [](const SceneFlowPair& p) { return p.name; })
      .def_property_readonly("pc1", [](py::object self) {
        const auto& p = self.cast<const SceneFlowPair&>();
        return View(p.pc1.data(), {p.pc1.rows(), 3}, self);
      })
      .def_property_readonly("pc2", [](py::object self) {
        const auto& p = self.cast<const SceneFlowPair&>();
        return View(p.pc2.data(), {p.pc2.rows(), 3}, self);
      })
      .def_property_readonly("flow", [](py::object self) {
        const auto& p = self.cast<const SceneFlowPair&>();
        return View(p.flow.data(), {p.flow.rows(), 3}, self);
      })
      .def_property_readonly("rgb1", [](py::object self) -> py::object {
        const auto& p = self.cast<const SceneFlowPair&>();
        if (p.rgb1.rows() == 0) return py::none();
        return View(p.rgb1.data(), {p.rgb1.rows(), 3}, self);
      })
      .def_property_readonly("rgb2", [](py::object self) -> py::object {
        const auto& p = self.cast<const SceneFlowPair&>();
        if (p.rgb2.rows() == 0) return py::none();
        return View(p.rgb2.data(), {p.rgb2.rows(), 3}, self);
      })
      .def_property_readonly("valid", [](py::object self) -> py::object {
        const auto& p = self.cast<const SceneFlowPair&>();
        if (p.valid.empty()) return py::none();
        return BoolView(p.valid, {static_cast<py::ssize_t>(p.valid.size())}, self);
      })
      .def_property_readonly("K", [](const SceneFlowPair& p) -> py::object {
        if (!(p.intrinsics.fx > 0)) return py::none();
        Camera camera;
        camera.intrinsics = p.intrinsics;
        return py::object(Intrinsic3x3({camera})[py::int_(0)]);
      });
}

// ---- functions ---------------------------------------------------------------------------------

SequencePtr Open(const std::string& spec, const std::string& name, const std::string& root) {
  const DataSpec parsed = ParseDataSpec(spec, root);
  auto seq = std::make_shared<Sequence>();
  RunReleased(0, [&] { *seq = OpenSequence(parsed, name); });
  return seq;
}

std::vector<std::string> List(const std::string& spec, const std::string& root) {
  return ListSequences(ParseDataSpec(spec, root));
}

std::vector<std::shared_ptr<SceneFlowPair>> OpenSceneFlow(const std::string& spec,
                                                          size_t max_pairs,
                                                          const std::string& root) {
  const DataSpec parsed = ParseDataSpec(spec, root);
  std::vector<SceneFlowPair> pairs;
  RunReleased(0, [&] { pairs = OpenSceneFlowPairs(parsed, max_pairs); });
  std::vector<std::shared_ptr<SceneFlowPair>> out;
  for (SceneFlowPair& p : pairs) out.push_back(std::make_shared<SceneFlowPair>(std::move(p)));
  return out;
}

py::tuple Lift(const Sequence& seq,
               py::handle uv,
               py::handle occluded,
               const std::string& interp,
               py::handle valid,
               py::handle query_frame,
               int threads) {
  ShapeChecker shapes;
  shapes.Bind("t", seq.NumFrames());
  const py::array uv_array = shapes.Check(uv, "uv", {"n", "t", 2});
  const py::array occ_array = shapes.Check(occluded, "occluded", {"n", "t"});
  const int n = static_cast<int>(shapes.Size("n")), t = seq.NumFrames();
  TrackSet tracks(n, t);
  const auto uv_values = ReadReal<float>(uv_array, "uv");
  std::copy(uv_values.data(), uv_values.data() + uv_values.size(), tracks.uv.begin());
  const auto occ_flags = ReadFlags(occ_array, "occluded");
  std::copy(occ_flags.data(), occ_flags.data() + occ_flags.size(), tracks.occluded.begin());
  if (valid.is_none()) {
    std::fill(tracks.valid.begin(), tracks.valid.end(), 1);
  } else {
    const auto flags = ReadFlags(shapes.Check(valid, "valid", {"n", "t"}), "valid");
    std::copy(flags.data(), flags.data() + flags.size(), tracks.valid.begin());
  }
  if (query_frame.is_none()) {
    tracks.SetQueriesToFirstVisible();
  } else {
    tracks.query_frame = ReadFrameIndices(shapes.Check(query_frame, "query_frame", {"n"}),
                                          "query_frame", t);
  }
  LiftOptions options;
  options.sampling.interp = ParseInterp(interp);
  LiftResult result;
  RunReleased(threads, [&] { result = LiftTracks(seq, tracks, options); });
  std::vector<uint8_t> origin(result.origin.size());
  for (size_t k = 0; k < origin.size(); ++k) origin[k] = static_cast<uint8_t>(result.origin[k]);
  return py::make_tuple(OwnedArray(std::move(result.tracks.xyz), {n, t, 3}),
                        OwnedArray(std::move(origin), {n, t}));
}

py::object Evaluate(const std::string& gt_spec,
                    const std::string& pred,
                    const std::vector<std::string>& metric_names,
                    py::handle query_mode,
                    const std::string& coords,
                    double survival_threshold_m,
                    const std::string& tapvid3d_scaling,
                    bool tapvid3d_fixed_threshold,
                    int tapvid3d_min_side,
                    py::handle novel_view_angles_deg,
                    int bootstrap_resamples,
                    uint64_t seed,
                    py::handle out,
                    const std::string& root,
                    int threads) {
  reports::EvalOptions options;
  options.gt_spec = gt_spec;
  options.data_root = root;
  options.pred = pred;
  std::string families;
  for (const std::string& name : metric_names) families += (families.empty() ? "" : ",") + name;
  options.families = reports::ParseMetricFamilies(families);
  if (!query_mode.is_none()) {
    options.query_mode = metrics::ParseQueryMode(query_mode.cast<std::string>());
  }
  options.coords = ParseCoordConvention(coords);
  options.survival_threshold_m = survival_threshold_m;
  options.tapvid3d_scaling = metrics::ParseTapvid3dScaling(tapvid3d_scaling);
  options.tapvid3d_fixed_threshold = tapvid3d_fixed_threshold;
  options.tapvid3d_min_side = tapvid3d_min_side;
  if (!novel_view_angles_deg.is_none()) {
    options.novel_view_angles_deg = novel_view_angles_deg.cast<std::vector<double>>();
  }
  options.bootstrap_resamples = bootstrap_resamples;
  options.seed = seed;
  if (!out.is_none()) options.out = py::str(out).cast<std::string>();
  nlohmann::json json;
  RunReleased(threads, [&] { json = reports::Evaluate(options).ToJson(); });
  return JsonToPython(json);
}

// reports/compare.h's flattening of a results bundle given as JSON text.
std::vector<std::pair<std::string, double>> FlattenResultsText(const std::string& text) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw py::value_error(fmt::format("results: not valid JSON ({})", e.what()));
  }
  return reports::FlattenResults(json);
}

py::dict WriteSynth(const std::string& preset,
                    uint64_t seed,
                    const std::string& format,
                    const std::string& out_dir,
                    py::handle num_frames,
                    py::handle num_tracks,
                    py::handle width,
                    py::handle height) {
  synth::SynthWriteOptions options;
  options.format = format;
  options.scene = synth::OptionsForSpec(fmt::format("{}:{}", preset, seed));
  if (!num_frames.is_none()) options.scene.num_frames = num_frames.cast<int>();
  if (!num_tracks.is_none()) options.scene.num_tracks = num_tracks.cast<int>();
  if (!width.is_none()) options.scene.width = width.cast<int>();
  if (!height.is_none()) options.scene.height = height.cast<int>();
  options.out_dir = out_dir;
  const std::string error = options.Validate();
  if (!error.empty()) throw py::value_error(error);
  synth::SynthWriteResult result;
  RunReleased(0, [&] { result = synth::WriteSynthFormat(options); });
  py::dict out;
  out["format"] = result.format;
  out["sequence_name"] = result.sequence_name;
  std::vector<std::string> paths;
  for (const auto& p : result.paths) paths.push_back(p.string());
  out["paths"] = paths;
  out["data_spec"] = result.data_spec;
  out["num_frames"] = result.num_frames;
  out["width"] = result.width;
  out["height"] = result.height;
  out["num_tracks"] = result.num_tracks;
  out["num_pairs"] = result.num_pairs;
  return out;
}

// `lt3d info`: what a data spec or a single data file holds, as FileInfo's JSON.
py::object Info(const std::string& input,
                const std::string& root,
                const std::string& sequence,
                int max_videos,
                int depth_frames,
                int64_t max_pairs) {
  if (max_pairs < 0) throw py::value_error(fmt::format("max_pairs: {} found, expected >= 0", max_pairs));
  DescribeDataOptions options;
  options.data_root = root;
  options.sequence = sequence;
  options.max_videos = max_videos;
  options.depth_frames = depth_frames;
  options.max_pairs = static_cast<size_t>(max_pairs);
  const std::string error = options.Validate();
  if (!error.empty()) throw py::value_error(error);
  nlohmann::json json;
  RunReleased(0, [&] { json = DescribeData(input, options).ToJson(); });
  return JsonToPython(json);
}

// `lt3d data list`: every built-in manifest's status under the data root (folders and counts,
// without looking inside each video).
py::list DataList(const std::string& root) {
  const std::filesystem::path data_root = DataRoot(root);
  std::vector<data_manifest::DatasetStatus> statuses;
  RunReleased(0, [&] { statuses = data_manifest::ListDatasets(data_root); });
  py::list out;
  for (const auto& status : statuses) out.append(JsonToPython(status.ToJson()));
  return out;
}

// `lt3d data verify NAME`: one dataset's status, each video's files checked (and the manifest's
// checksums when asked). Returned whether complete or not ("complete" says which).
py::object DataVerify(const std::string& name, const std::string& root, bool checksums) {
  const data_manifest::Manifest& manifest = data_manifest::FindManifest(name);
  data_manifest::VerifyOptions options;
  options.check_checksums = checksums;
  const std::filesystem::path data_root = DataRoot(root);
  nlohmann::json json;
  RunReleased(0, [&] { json = data_manifest::CheckDataset(manifest, data_root, options).ToJson(); });
  return JsonToPython(json);
}

}  // namespace

void BindData(py::module_& m) {
  BindTrackSet(m);
  BindSequence(m);
  m.def("open", &Open, py::arg("spec"), py::arg("name"), py::arg("root"));
  m.def("list_sequences", &List, py::arg("spec"), py::arg("root"));
  m.def("open_scene_flow", &OpenSceneFlow, py::arg("spec"), py::arg("max_pairs"), py::arg("root"));
  m.def("lift", &Lift, py::arg("seq"), py::arg("uv"), py::arg("occluded"), py::arg("interp"),
        py::arg("valid"), py::arg("query_frame"), py::arg("threads"));
  m.def("evaluate", &Evaluate, py::arg("gt_spec"), py::arg("pred"), py::arg("metrics"),
        py::arg("query_mode"), py::arg("coords"), py::arg("survival_threshold_m"),
        py::arg("tapvid3d_scaling"), py::arg("tapvid3d_fixed_threshold"),
        py::arg("tapvid3d_min_side"), py::arg("novel_view_angles_deg"),
        py::arg("bootstrap_resamples"), py::arg("seed"), py::arg("out"), py::arg("root"),
        py::arg("threads"));
  m.def("flatten_results", &FlattenResultsText, py::arg("text"));
  m.def("info", &Info, py::arg("input"), py::arg("root"), py::arg("sequence"),
        py::arg("max_videos"), py::arg("depth_frames"), py::arg("max_pairs"));
  m.def("data_list", &DataList, py::arg("root"));
  m.def("data_verify", &DataVerify, py::arg("name"), py::arg("root"), py::arg("checksums"));
  m.def("write_synth", &WriteSynth, py::arg("preset"), py::arg("seed"), py::arg("format"),
        py::arg("out_dir"), py::arg("num_frames"), py::arg("num_tracks"), py::arg("width"),
        py::arg("height"));
}

}  // namespace lt3d::python
