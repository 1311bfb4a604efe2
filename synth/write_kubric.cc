#include "synth/write_kubric.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <optional>

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"

namespace lt3d::synth {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

std::string FramePath(const char* prefix, int t, const char* ext) {
  return fmt::format("{}_{:05d}.{}", prefix, t, ext);
}

// A hue palette like Kubric's: black background, then evenly spaced hues (the colours are for
// viewing only; readers use the indices).
std::vector<cv::Vec3b> KubricPalette(int num_colors) {
  std::vector<cv::Vec3b> palette(num_colors, cv::Vec3b(0, 0, 0));
  for (int i = 1; i < num_colors; ++i) {
    const double hue = 6.0 * (i - 1) / std::max(1, num_colors - 1);
    const double x = 1 - std::abs(std::fmod(hue, 2.0) - 1);
    const double rgb[6][3] = {{1, x, 0}, {x, 1, 0}, {0, 1, x}, {0, x, 1}, {x, 0, 1}, {1, 0, x}};
    for (int c = 0; c < 3; ++c)
      palette[i][c] =
          static_cast<uint8_t>(std::lround(55 + 200 * rgb[static_cast<int>(hue) % 6][c]));
  }
  return palette;
}

Json Row(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }
Json Row(const Eigen::Quaterniond& q) { return Json::array({q.w(), q.x(), q.y(), q.z()}); }

// Optical flow of every frame (CV_32FC2 u, v): forward[t] towards t + 1, backward[t] towards t - 1.
struct Flows {
  std::vector<cv::Mat> forward, backward;
};

// What both WriteKubric overloads write.
struct Clip {
  int num_frames = 0, width = 0, height = 0;
  std::vector<Camera> cameras;
  std::function<FrameData(int)> frame;
  std::optional<Flows> flows;
};

void WriteFlowFiles(const fs::path& dir, const Flows& flows, int num_frames) {
  Json ranges;
  for (bool forward : {true, false}) {
    const char* key = forward ? "forward_flow" : "backward_flow";
    const std::vector<cv::Mat>& maps = forward ? flows.forward : flows.backward;
    double lo = 0, hi = 0;
    for (const cv::Mat& m : maps) {
      double a, b;
      cv::minMaxLoc(m.reshape(1), &a, &b);
      lo = std::min(lo, a);
      hi = std::max(hi, b);
    }
    ranges[key] = {{"min", lo}, {"max", hi}};
    const double scale = hi > lo ? 65535.0 / (hi - lo) : 0.0;
    ParallelForRethrow(num_frames, [&](int t) {
      cv::Mat png(maps[t].size(), CV_16UC3);
      for (int v = 0; v < png.rows; ++v) {
        for (int u = 0; u < png.cols; ++u) {
          const cv::Vec2f f = maps[t].at<cv::Vec2f>(v, u);
          auto encode = [&](float x) {
            return static_cast<uint16_t>(std::lround((x - lo) * scale));
          };
          png.at<cv::Vec3w>(v, u) = cv::Vec3w(encode(f[1]), encode(f[0]), 0);
        }
      }
      WritePng16(dir / FramePath(key, t, "png"), png);
    });
  }
  WriteFileAtomic(dir / "data_ranges.json", ranges.dump(4));
}

void WriteClip(const Clip& clip,
               const std::vector<KubricInstancePoses>& instances,
               const fs::path& dir,
               const KubricWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "Kubric writer options: {}", why);
  const int T = clip.num_frames, W = clip.width, H = clip.height;
  LT3D_CHECK_INPUT(T > 0 && static_cast<int>(clip.cameras.size()) == T,
                   InvalidArgument,
                   "Kubric writer: {} cameras for {} frames",
                   clip.cameras.size(),
                   T);
  const Intrinsics k = clip.cameras.front().intrinsics;
  for (int t = 0; t < T; ++t) {
    const Intrinsics& c = clip.cameras[t].intrinsics;
    LT3D_CHECK_INPUT(
        c.fx == k.fx && c.fy == k.fy && c.cx == k.cx && c.cy == k.cy && c.width == W &&
            c.height == H,
        InvalidArgument,
        "Kubric writer: frame {} has other intrinsics than frame 0 (Kubric has one camera model)",
        t);
  }
  LT3D_CHECK_INPUT(std::abs(k.fx - k.fy) <= 1e-9 * k.fx &&
                       std::abs(k.cx - (0.5 * W - 0.5)) < 1e-6 &&
                       std::abs(k.cy - (0.5 * H - 0.5)) < 1e-6,
                   InvalidArgument,
                   "Kubric writer: intrinsics fx={} fy={} cx={} cy={} (Kubric needs fx = fy and "
                   "the principal point "
                   "at the image centre, cx = {}, cy = {})",
                   k.fx,
                   k.fy,
                   k.cx,
                   k.cy,
                   0.5 * W - 0.5,
                   0.5 * H - 0.5);
  LT3D_CHECK_INPUT(instances.size() <= 255,
                   InvalidArgument,
                   "Kubric writer: {} instances (at most 255 fit the 8-bit segmentation)",
                   instances.size());
  for (size_t i = 0; i < instances.size(); ++i) {
    LT3D_CHECK_INPUT(static_cast<int>(instances[i].world_from_object.size()) == T,
                     InvalidArgument,
                     "Kubric writer: instance {} has {} poses for {} frames",
                     i,
                     instances[i].world_from_object.size(),
                     T);
  }
  const double focal_mm = k.fx / std::max(W, H) * options.sensor_width_mm;
  const int num_ids = static_cast<int>(instances.size()) + 1;
  const std::vector<cv::Vec3b> palette = KubricPalette(num_ids);

  WriteFolderAtomically(dir, [&](const fs::path& out) {
    ParallelForRethrow(T, [&](int t) {
      const FrameData f = clip.frame(t);
      LT3D_CHECK_INPUT(
          f.rgb.type() == CV_8UC3 && f.rgb.cols == W && f.rgb.rows == H &&
              f.depth.type() == CV_32FC1 && f.depth.size() == f.rgb.size() &&
              f.mask.type() == CV_32SC1 && f.mask.size() == f.rgb.size(),
          InvalidArgument,
          "Kubric writer: frame {} needs CV_8UC3 rgb, CV_32FC1 depth and CV_32SC1 mask of {}x{}",
          t,
          W,
          H);
      cv::Mat rgba;
      cv::cvtColor(f.rgb, rgba, cv::COLOR_RGB2RGBA);
      WriteImage8(out / FramePath("rgba", t, "png"), rgba);

      cv::Mat distance(H, W, CV_32FC1);
      for (int v = 0; v < H; ++v) {
        const double ry = (v - k.cy) / k.fy;
        for (int u = 0; u < W; ++u) {
          const double rx = (u - k.cx) / k.fx;
          const float z = f.depth.at<float>(v, u);
          distance.at<float>(v, u) = (z > 0 && std::isfinite(z))
                                         ? static_cast<float>(z * std::sqrt(rx * rx + ry * ry + 1))
                                         : 0.f;
        }
      }
      WriteTiffFloat(out / FramePath("depth", t, "tiff"), distance);

      double min_id, max_id;
      cv::minMaxLoc(f.mask, &min_id, &max_id);
      LT3D_CHECK_INPUT(
          min_id >= 0 && max_id < num_ids,
          InvalidArgument,
          "Kubric writer: frame {} mask holds id {} (expected 0..{}: one per instance)",
          t,
          min_id < 0 ? min_id : max_id,
          num_ids - 1);
      WriteFileAtomic(out / FramePath("segmentation", t, "png"), EncodePalettePng(f.mask, palette));

      if (!f.normals.empty()) {
        LT3D_CHECK_INPUT(f.normals.type() == CV_32FC3 && f.normals.size() == f.rgb.size(),
                         InvalidArgument,
                         "Kubric writer: frame {} normals must be CV_32FC3 of the frame size",
                         t);
        cv::Mat png(H, W, CV_16UC3);
        for (int v = 0; v < H; ++v) {
          for (int u = 0; u < W; ++u) {
            const cv::Vec3f n = f.normals.at<cv::Vec3f>(v, u);
            cv::Vec3w& p = png.at<cv::Vec3w>(v, u);
            for (int c = 0; c < 3; ++c) {
              p[c] = static_cast<uint16_t>(
                  std::lround(std::clamp((n[c] + 1.0) * 65535.0 / 2.0, 0.0, 65535.0)));
            }
          }
        }
        WritePng16(out / FramePath("normal", t, "png"), png);
      }
    });
    if (clip.flows) WriteFlowFiles(out, *clip.flows, T);

    Json camera;
    camera["focal_length"] = focal_mm;
    camera["sensor_width"] = options.sensor_width_mm;
    camera["sensor_height"] = options.sensor_width_mm * std::min(W, H) / std::max(W, H);
    camera["field_of_view"] = 2 * std::atan(options.sensor_width_mm / (2 * focal_mm));
    camera["K"] = Json::array({Json::array({k.fx / W, 0.0, -0.5}),
                               Json::array({0.0, -k.fy / H, -0.5}),
                               Json::array({0.0, 0.0, -1.0})});
    Json positions = Json::array(), quaternions = Json::array();
    for (const Camera& cam : clip.cameras) {
      const Rigid3 world_from_cam = cam.WorldFromCam();
      // Blender cameras look along -z with y up: R(q) = R_cv * diag(1, -1, -1).
      const Eigen::Matrix3d r =
          world_from_cam.rotation.toRotationMatrix() * Eigen::Vector3d(1, -1, -1).asDiagonal();
      positions.push_back(Row(world_from_cam.translation));
      quaternions.push_back(Row(Eigen::Quaterniond(r).normalized()));
    }
    camera["positions"] = positions;
    camera["quaternions"] = quaternions;

    Json instance_list = Json::array();
    for (const KubricInstancePoses& inst : instances) {
      Json j;
      j["asset_id"] = inst.asset_id;
      Json pos = Json::array(), quat = Json::array(), boxes = Json::array();
      for (const Rigid3& world_from_object : inst.world_from_object) {
        pos.push_back(Row(world_from_object.translation));
        quat.push_back(Row(world_from_object.rotation));
        Json corners = Json::array();
        for (int c = 0; c < 8; ++c) {
          // itertools.product order over (x, y, z) in {-, +}: x varies slowest.
          const Eigen::Vector3d corner((c & 4) ? 1 : -1, (c & 2) ? 1 : -1, (c & 1) ? 1 : -1);
          corners.push_back(Row(world_from_object * corner.cwiseProduct(inst.half_extents)));
        }
        boxes.push_back(corners);
      }
      j["positions"] = pos;
      j["quaternions"] = quat;
      j["bboxes_3d"] = boxes;
      instance_list.push_back(j);
    }

    Json root;
    root["metadata"] = {{"resolution", Json::array({W, H})},
                        {"num_frames", T},
                        {"frame_rate", options.frame_rate},
                        {"num_instances", instances.size()},
                        {"seed", options.seed}};
    root["camera"] = camera;
    root["instances"] = instance_list;
    WriteFileAtomic(out / "metadata.json", root.dump(4));
  });
}

}  // namespace

std::string KubricWriteOptions::Validate() const {
  if (!(sensor_width_mm > 0))
    return fmt::format("sensor_width_mm {} (expected > 0)", sensor_width_mm);
  if (!(frame_rate > 0)) return fmt::format("frame_rate {} (expected > 0)", frame_rate);
  return "";
}

void WriteKubric(const Sequence& sequence,
                 const std::vector<KubricInstancePoses>& instances,
                 const fs::path& dir,
                 const KubricWriteOptions& options) {
  LT3D_CHECK_INPUT(sequence.frames != nullptr,
                   InvalidArgument,
                   "Kubric writer: sequence {} has no frames",
                   sequence.name);
  Clip clip;
  clip.num_frames = sequence.NumFrames();
  clip.width = sequence.width;
  clip.height = sequence.height;
  clip.cameras = sequence.cameras;
  clip.frame = [&sequence](int t) { return sequence.Frame(t); };
  WriteClip(clip, instances, dir, options);
}

std::vector<KubricInstancePoses> KubricInstancesOf(const SynthScene& scene) {
  std::vector<KubricInstancePoses> instances;
  for (int k = 0; k < scene.NumObjects(); ++k) {
    const SceneObject& object = scene.Object(k);
    KubricInstancePoses inst;
    switch (object.shape) {
      case ShapeKind::kBox:
        inst.asset_id = "box";
        break;
      case ShapeKind::kSphere:
        inst.asset_id = "sphere";
        break;
      case ShapeKind::kCylinder:
        inst.asset_id = "cylinder";
        break;
      case ShapeKind::kBlob:
        inst.asset_id = "blob";
        break;
    }
    inst.half_extents = object.size;
    for (int t = 0; t < scene.NumFrames(); ++t)
      inst.world_from_object.push_back(scene.State(k, t).world_from_object);
    instances.push_back(std::move(inst));
  }
  return instances;
}

void WriteKubric(const SynthScene& scene, const fs::path& dir, const KubricWriteOptions& options) {
  const int T = scene.NumFrames();
  Clip clip;
  clip.num_frames = T;
  clip.width = scene.Options().width;
  clip.height = scene.Options().height;
  clip.cameras = scene.Cameras();

  // Render once: frames and the surface point of every pixel (for the flows).
  std::vector<FrameData> frames(T);
  std::vector<std::vector<SurfacePoint>> surfaces(T);
  ParallelForRethrow(T, [&](int t) { frames[t] = scene.Render(t, &surfaces[t]); });
  clip.frame = [&frames](int t) { return frames[t]; };

  Flows flows;
  for (int t = 0; t < T; ++t) {
    for (int step : {1, -1}) {
      cv::Mat flow(clip.height, clip.width, CV_32FC2, cv::Scalar(0, 0));
      const int s = t + step;
      if (s >= 0 && s < T) {
        const Camera& cam = scene.Cameras()[s];
        ParallelFor(0, clip.height, [&](std::ptrdiff_t v) {
          for (int u = 0; u < clip.width; ++u) {
            const SurfacePoint& p = surfaces[t][static_cast<size_t>(v) * clip.width + u];
            if (p.instance < 0) continue;
            const Eigen::Vector3d x_in_cam = cam.cam_from_world * scene.PointInWorld(p, s);
            if (x_in_cam.z() <= 0) continue;
            const Eigen::Vector2d uv = cam.intrinsics.Project(x_in_cam);
            flow.at<cv::Vec2f>(static_cast<int>(v), u) =
                cv::Vec2f(static_cast<float>(uv.x() - u), static_cast<float>(uv.y() - v));
          }
        });
      }
      (step == 1 ? flows.forward : flows.backward).push_back(flow);
    }
  }
  clip.flows = std::move(flows);
  WriteClip(clip, KubricInstancesOf(scene), dir, options);
}

}  // namespace lt3d::synth
