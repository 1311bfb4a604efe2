#include "metrics/novel_view.h"

#include <cmath>

#include <Eigen/Geometry>

#include "core/error.h"

namespace lt3d::metrics {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

void NovelViewOptions::Validate() const {
  LT3D_CHECK_INPUT(!angles_deg.empty(), InvalidArgument, "novel view: no angles");
  LT3D_CHECK_INPUT(up_in_world.norm() > 0, InvalidArgument, "novel view: up axis must be non-zero");
  LT3D_CHECK_INPUT(
      look_at_in_world.allFinite(), InvalidArgument, "novel view: look-at point must be finite");
}

MetricMap NovelViewResult::Values() const {
  MetricMap m;
  for (const NovelViewAngleResult& a : angles) {
    const long deg = std::lround(a.angle_deg);
    m[fmt::format("delta_avg_{}deg", deg)] = a.delta_avg;
    for (int k = 0; k < kNumThresholds; ++k) {
      m[fmt::format("pts_within_{}_{}deg", kThresholds[k], deg)] = a.pts_within[k];
    }
  }
  return m;
}

nlohmann::json NovelViewResult::ToJson() const {
  nlohmann::json out = nlohmann::json::array();
  for (const NovelViewAngleResult& a : angles) {
    nlohmann::json pts = nlohmann::json::array();
    for (double v : a.pts_within) pts.push_back(JsonNumber(v));
    out.push_back({{"angle_deg", a.angle_deg},
                   {"visible", a.visible},
                   {"pts_within", pts},
                   {"delta_avg", JsonNumber(a.delta_avg)}});
  }
  return out;
}

Camera RotatedLookAtCamera(const Camera& original,
                           double angle_rad,
                           const Eigen::Vector3d& look_at_in_world,
                           const Eigen::Vector3d& up_in_world) {
  const Eigen::Vector3d axis = up_in_world.normalized();
  const Eigen::Vector3d centre =
      look_at_in_world +
      Eigen::AngleAxisd(angle_rad, axis) * (original.CentreInWorld() - look_at_in_world);
  const Eigen::Vector3d view = look_at_in_world - centre;
  LT3D_CHECK_INPUT(view.norm() > 1e-9 && view.normalized().cross(axis).norm() > 1e-9,
                   InvalidArgument,
                   "novel view: the camera looks along the up axis (or sits on the look-at point)");
  Camera out;
  out.intrinsics = original.intrinsics;
  out.cam_from_world = LookAtCamFromWorld(centre, look_at_in_world, axis);
  return out;
}

namespace {

// Pixel of x_in_world in `camera`, false when behind it or not finite.
bool ProjectInFront(const Camera& camera, const Eigen::Vector3f& x_in_world, Eigen::Vector2d* uv) {
  const Eigen::Vector3d x_in_cam = camera.cam_from_world * x_in_world.cast<double>();
  if (!(x_in_cam.z() > 0)) return false;
  *uv = camera.intrinsics.Project(x_in_cam);
  return uv->allFinite();
}

}  // namespace

NovelViewResult ComputeNovelView(const TrackSet& gt,
                                 const TrackSet& pred,
                                 const std::vector<Camera>& cameras,
                                 const NovelViewOptions& options) {
  options.Validate();
  CheckSameShape(gt, pred, "novel view");
  const int N = gt.num_tracks, T = gt.num_frames;
  LT3D_CHECK_INPUT(cameras.size() == 1 || cameras.size() == static_cast<size_t>(T),
                   InvalidArgument,
                   "novel view: {} cameras for {} frames: give one per frame or one for all",
                   cameras.size(),
                   T);
  for (const Camera& c : cameras) {
    const std::string error = c.intrinsics.Validate();
    LT3D_CHECK_INPUT(error.empty(), InvalidArgument, "novel view: camera intrinsics: {}", error);
  }

  NovelViewResult result;
  for (double angle_deg : options.angles_deg) {
    std::vector<Camera> rotated;
    for (const Camera& c : cameras) {
      rotated.push_back(RotatedLookAtCamera(
          c, angle_deg * kPi / 180.0, options.look_at_in_world, options.up_in_world));
    }
    struct Counts {
      int64_t visible = 0;
      std::array<int64_t, kNumThresholds> within{};
      Counts& operator+=(const Counts& o) {
        visible += o.visible;
        for (int k = 0; k < kNumThresholds; ++k) within[k] += o.within[k];
        return *this;
      }
    };
    const Counts counts = SumOverTrackBlocks<Counts>(N, [&](int begin, int end) {
      Counts c;
      for (int i = begin; i < end; ++i) {
        for (int t = 0; t < T; ++t) {
          if (!InEvalMask(options.query_mode, t, gt.query_frame[i]) || !gt.Valid(i, t) ||
              gt.Occluded(i, t)) {
            continue;
          }
          ++c.visible;
          const Camera& camera = rotated.size() == 1 ? rotated[0] : rotated[t];
          Eigen::Vector2d gt_uv, pred_uv;
          if (!ProjectInFront(camera, gt.Xyz(i, t), &gt_uv) ||
              !ProjectInFront(camera, pred.Xyz(i, t), &pred_uv)) {
            continue;
          }
          const double dx = (pred_uv.x() - gt_uv.x()) * 256.0 / camera.intrinsics.width;
          const double dy = (pred_uv.y() - gt_uv.y()) * 256.0 / camera.intrinsics.height;
          const double d2 = dx * dx + dy * dy;
          for (int k = 0; k < kNumThresholds; ++k)
            c.within[k] += d2 < kThresholds[k] * kThresholds[k];
        }
      }
      return c;
    });
    NovelViewAngleResult a;
    a.angle_deg = angle_deg;
    a.visible = counts.visible;
    a.within = counts.within;
    for (int k = 0; k < kNumThresholds; ++k)
      a.pts_within[k] = Ratio(counts.within[k], counts.visible);
    a.delta_avg = MeanOf(a.pts_within);
    result.angles.push_back(a);
  }
  return result;
}

}  // namespace lt3d::metrics
