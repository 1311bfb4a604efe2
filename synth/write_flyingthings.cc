#include "synth/write_flyingthings.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>

#include <unistd.h>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/flo.h"
#include "core/image_io.h"
#include "core/npy.h"
#include "core/parallel.h"
#include "core/pfm.h"

namespace lt3d::synth {

namespace fs = std::filesystem;

namespace {

// The FlyingThings3D camera of HPLFlowNet / PointPWC (loaders/flyingthings.h).
constexpr double kFocalPx = 1050.0;
constexpr double kCx = 479.5;
constexpr double kCy = 269.5;
constexpr double kBaseline = 1.0;

fs::path MakeDir(const fs::path& path) {
  fs::create_directories(path);
  return path;
}

std::string BlenderMatrixLine(const char* which, const Rigid3& world_from_cam_cv) {
  const Eigen::Matrix4d blender_from_cv = Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
  const Eigen::Matrix4d m = world_from_cam_cv.Matrix() * blender_from_cv;
  std::string line = which;
  for (int i = 0; i < 16; ++i) line += fmt::format(" {:.17g}", m(i / 4, i % 4));
  return line + "\n";
}

}  // namespace

bool IsFlyingThingsCamera(const Intrinsics& k) {
  return std::abs(k.fx - kFocalPx) < 1e-9 && std::abs(k.fy - kFocalPx) < 1e-9 &&
         std::abs(k.cx - kCx) < 1e-9 && std::abs(k.cy - kCy) < 1e-9;
}

std::string FlyingThingsWriteOptions::Validate() const {
  if (first_frame < 0) return fmt::format("first_frame {} (expected >= 0)", first_frame);
  if (scene.empty() || fs::path(scene).is_absolute() || scene.find("..") != std::string::npos) {
    return fmt::format("scene '{}' (expected a relative path such as TRAIN/A/0000)", scene);
  }
  return "";
}

std::string FlyingThingsHplWriteOptions::Validate() const {
  if (split != "train" && split != "val")
    return fmt::format("split '{}' (expected train or val)", split);
  if (first_id < 0) return fmt::format("first_id {} (expected >= 0)", first_id);
  if (!(max_depth_m > 0)) return fmt::format("max_depth_m {} (expected > 0)", max_depth_m);
  return "";
}

void WriteFlyingThings(const SynthScene& scene,
                       const fs::path& dir,
                       const FlyingThingsWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "FlyingThings3D writer options: {}", why);
  const int T = scene.NumFrames();
  for (int t = 0; t < T; ++t) {
    const Intrinsics& k = scene.Cameras()[t].intrinsics;
    LT3D_CHECK_INPUT(IsFlyingThingsCamera(k),
                     InvalidArgument,
                     "FlyingThings3D writer: frame {} camera fx={} fy={} cx={} cy={} (the format "
                     "needs fx = fy = 1050, "
                     "cx = 479.5, cy = 269.5: use the flyingthings preset, 960x540 with "
                     "focal_per_width = 1050 / 960)",
                     t,
                     k.fx,
                     k.fy,
                     k.cx,
                     k.cy);
  }
  const int W = scene.Options().width, H = scene.Options().height;
  const std::string& S = options.scene;

  WriteFolderAtomically(dir, [&](const fs::path& out) {
    const fs::path rgb_dir = MakeDir(out / "frames_cleanpass" / S / "left");
    const fs::path disp_dir = MakeDir(out / "disparity" / S / "left");
    const fs::path change_dir = MakeDir(out / "disparity_change" / S / "into_future" / "left");
    const fs::path flow_dir = MakeDir(out / "optical_flow" / S / "into_future" / "left");
    const fs::path occ_dir = MakeDir(out / "flow_occlusions" / S / "into_future" / "left");
    const fs::path camera_dir = MakeDir(out / "camera_data" / S);

    ParallelForRethrow(T, [&](int t) {
      std::vector<SurfacePoint> surface;
      const FrameData frame = scene.Render(t, &surface);
      const std::string stem = fmt::format("{:04d}", options.first_frame + t);
      WriteImage8(rgb_dir / (stem + ".png"), frame.rgb);

      cv::Mat disparity(H, W, CV_32FC1);
      for (int v = 0; v < H; ++v) {
        for (int u = 0; u < W; ++u) {
          const float z = frame.depth.at<float>(v, u);
          disparity.at<float>(v, u) =
              (z > 0 && std::isfinite(z)) ? static_cast<float>(kFocalPx * kBaseline / z) : 0.f;
        }
      }
      WritePfm(disp_dir / (stem + ".pfm"), disparity);
      if (t + 1 >= T) return;

      const Camera& next_cam = scene.Cameras()[t + 1];
      cv::Mat change(H, W, CV_32FC1, cv::Scalar(0));
      cv::Mat flow(H, W, CV_32FC3, cv::Scalar(0, 0, 0));
      cv::Mat occluded(H, W, CV_8UC1, cv::Scalar(255));
      for (int v = 0; v < H; ++v) {
        for (int u = 0; u < W; ++u) {
          const SurfacePoint& p = surface[static_cast<size_t>(v) * W + u];
          if (p.instance < 0) continue;
          const PointObservation obs = scene.Observe(p, t + 1);
          const double d = disparity.at<float>(v, u);
          if (obs.x_in_cam.z() <= 0) {
            change.at<float>(v, u) = static_cast<float>(-d);
            continue;
          }
          change.at<float>(v, u) = static_cast<float>(kFocalPx * kBaseline / obs.x_in_cam.z() - d);
          const Eigen::Vector2d uv = next_cam.intrinsics.Project(obs.x_in_cam);
          flow.at<cv::Vec3f>(v, u) =
              cv::Vec3f(static_cast<float>(uv.x() - u), static_cast<float>(uv.y() - v), 0.f);
          occluded.at<uint8_t>(v, u) = obs.occluded ? 255 : 0;
        }
      }
      WritePfm(change_dir / (stem + ".pfm"), change);
      if (options.flow_as_flo) {
        cv::Mat uv, channels[2];
        cv::extractChannel(flow, channels[0], 0);
        cv::extractChannel(flow, channels[1], 1);
        cv::merge(channels, 2, uv);
        WriteFlo(flow_dir / ("OpticalFlowIntoFuture_" + stem + "_L.flo"), uv);
      } else {
        WritePfm(flow_dir / ("OpticalFlowIntoFuture_" + stem + "_L.pfm"), flow);
      }
      WriteImage8(occ_dir / (stem + ".png"), occluded);
    });

    std::string camera_text;
    for (int t = 0; t < T; ++t) {
      const Rigid3 world_from_left = scene.Cameras()[t].WorldFromCam();
      const Rigid3 world_from_right = world_from_left * Rigid3(Eigen::Quaterniond::Identity(),
                                                               Eigen::Vector3d(kBaseline, 0, 0));
      camera_text += fmt::format("Frame {}\n", options.first_frame + t);
      camera_text += BlenderMatrixLine("L", world_from_left);
      camera_text += BlenderMatrixLine("R", world_from_right);
      camera_text += "\n";
    }
    WriteFileAtomic(camera_dir / "camera_data.txt", camera_text);
  });
}

void WriteFlyingThingsHpl(const std::vector<SceneFlowPair>& pairs,
                          const fs::path& dir,
                          const FlyingThingsHplWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "FlyingThings3D HPL writer options: {}", why);
  for (const SceneFlowPair& pair : pairs) {
    LT3D_CHECK_INPUT(
        pair.flow.rows() == pair.pc1.rows() &&
            (pair.valid.empty() || pair.valid.size() == size_t(pair.pc1.rows())),
        InvalidArgument,
        "FlyingThings3D HPL writer: pair {} has {} points, {} flows and {} valid flags",
        pair.name,
        pair.pc1.rows(),
        pair.flow.rows(),
        pair.valid.size());
  }
  WriteFolderAtomically(dir, [&](const fs::path& out) {
    const fs::path split_dir = MakeDir(out / options.split);
    ParallelForRethrow(static_cast<int>(pairs.size()), [&](int i) {
      const SceneFlowPair& pair = pairs[i];
      std::vector<float> pc1, pc2;
      for (Eigen::Index p = 0; p < pair.pc1.rows(); ++p) {
        if (!pair.valid.empty() && pair.valid[p] == 0) continue;
        const Eigen::Vector3f a = pair.pc1.row(p).transpose();
        const Eigen::Vector3f b = a + Eigen::Vector3f(pair.flow.row(p).transpose());
        if (!(a.z() < options.max_depth_m && b.z() < options.max_depth_m)) continue;
        // HPLFlowNet's axes: x and z negated (z < 0 in front of the camera).
        for (const auto& [cloud, x] : {std::pair{&pc1, a}, std::pair{&pc2, b}}) {
          cloud->insert(cloud->end(), {-x.x(), x.y(), -x.z()});
        }
      }
      const fs::path sample = MakeDir(split_dir / fmt::format("{:07d}", options.first_id + i));
      const size_t n = pc1.size() / 3;
      WriteNpy(sample / "pc1.npy", NpyArray::FromFloat({n, 3}, pc1.data()));
      WriteNpy(sample / "pc2.npy", NpyArray::FromFloat({n, 3}, pc2.data()));
    });
  });
}

}  // namespace lt3d::synth
