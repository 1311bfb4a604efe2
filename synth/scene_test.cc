#include "synth/scene.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "synth/options.h"
#include "synth/random.h"

namespace lt3d::synth {
namespace {

SynthOptions SmallKubric(uint64_t seed) {
  SynthOptions options = ParsePreset("kubric");
  options.seed = seed;
  options.num_frames = 12;
  options.width = 96;
  options.height = 96;
  return options;
}

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  CHECK(a.isContinuous());
  CHECK(b.isContinuous());
  return std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// Surface points of each object seen in some frame, a few per object.
std::vector<std::vector<SurfacePoint>> SeenObjectPoints(const SynthScene& scene, int per_object) {
  std::vector<std::vector<SurfacePoint>> points(scene.NumObjects());
  for (int t = 0; t < scene.NumFrames(); ++t) {
    std::vector<SurfacePoint> surface;
    scene.Render(t, &surface);
    for (size_t p = 0; p < surface.size(); p += 7) {
      const int k = surface[p].instance - 1;
      if (k >= 0 && static_cast<int>(points[k].size()) < per_object)
        points[k].push_back(surface[p]);
    }
  }
  return points;
}

TEST_CASE("scene: same seed gives the same scene and renders, another seed another") {
  const SynthScene a(SmallKubric(3)), b(SmallKubric(3)), c(SmallKubric(4));
  REQUIRE(a.NumObjects() == b.NumObjects());
  for (int t : {0, 11}) {
    const FrameData fa = a.Render(t), fb = b.Render(t), fc = c.Render(t);
    CHECK(SameBits(fa.rgb, fb.rgb));
    CHECK(SameBits(fa.depth, fb.depth));
    CHECK(SameBits(fa.mask, fb.mask));
    CHECK(SameBits(fa.normals, fb.normals));
    CHECK_FALSE(SameBits(fa.rgb, fc.rgb));
  }
}

TEST_CASE("scene: object counts follow the options and at least one object deforms") {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    SynthOptions options = SmallKubric(seed);
    options.num_frames = 2;
    const SynthScene scene(options);
    CHECK(scene.NumObjects() >= options.min_objects);
    CHECK(scene.NumObjects() <= options.max_objects);
    int deformable = 0;
    for (int k = 0; k < scene.NumObjects(); ++k) deformable += scene.Object(k).IsRigid() ? 0 : 1;
    CHECK(deformable == options.num_deformable);
  }
}

TEST_CASE("scene: rigid objects keep their point distances, blobs change them") {
  const SynthScene scene(SmallKubric(5));
  const auto points = SeenObjectPoints(scene, 6);
  int blobs_checked = 0;
  for (int k = 0; k < scene.NumObjects(); ++k) {
    if (points[k].size() < 2) continue;
    const SurfacePoint& p = points[k].front();
    const SurfacePoint& q = points[k].back();
    const double d0 = (scene.PointInWorld(p, 0) - scene.PointInWorld(q, 0)).norm();
    double max_change = 0;
    for (int t = 1; t < scene.NumFrames(); ++t) {
      const double d = (scene.PointInWorld(p, t) - scene.PointInWorld(q, t)).norm();
      max_change = std::max(max_change, std::abs(d - d0) / d0);
    }
    if (scene.Object(k).IsRigid()) {
      CHECK(max_change < 1e-9);
    } else {
      CHECK(max_change > 0.01);
      ++blobs_checked;
    }
  }
  CHECK(blobs_checked >= 1);
}

// Points on the surface of an object's rest shape: box corners, cylinder rims, and a spiral of
// points over spheres and blobs.
std::vector<Eigen::Vector3d> RestSurfacePoints(const SceneObject& object) {
  std::vector<Eigen::Vector3d> points;
  const Eigen::Vector3d& h = object.size;
  switch (object.shape) {
    case ShapeKind::kBox:
      for (int i = 0; i < 8; ++i) {
        points.emplace_back(
            (i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z());
      }
      break;
    case ShapeKind::kCylinder:
      for (int a = 0; a < 180; ++a) {
        const double angle = 2 * 3.14159265358979323846 * a / 180;
        for (double z : {-h.z(), h.z()})
          points.emplace_back(h.x() * std::cos(angle), h.x() * std::sin(angle), z);
      }
      break;
    case ShapeKind::kSphere:
    case ShapeKind::kBlob:
      for (int i = 0; i < 2000; ++i) {
        const double z = 1 - 2 * (i + 0.5) / 2000, r = std::sqrt(1 - z * z), angle = 2.39996323 * i;
        points.push_back(
            Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), z).cwiseProduct(h));
      }
      break;
  }
  return points;
}

TEST_CASE("scene: falling objects move, touch the ground at bounces and never go below it") {
  // 4 s at 250 fps, so each bounce is sampled within a few millimetres of the contact.
  SynthOptions options = SmallKubric(6);
  options.num_frames = 1000;
  options.fps = 250;
  const SynthScene scene(options);
  for (int k = 0; k < scene.NumObjects(); ++k) {
    const Eigen::Vector3d first = scene.State(k, 0).world_from_object.translation;
    const Eigen::Vector3d last =
        scene.State(k, scene.NumFrames() - 1).world_from_object.translation;
    CHECK((last - first).norm() > 0.01);
    std::vector<SurfacePoint> points;
    for (const Eigen::Vector3d& x : RestSurfacePoints(scene.Object(k)))
      points.push_back({k + 1, x});
    double lowest = std::numeric_limits<double>::infinity();
    for (int t = 0; t < scene.NumFrames(); ++t) {
      double lowest_now = std::numeric_limits<double>::infinity();
      for (const SurfacePoint& p : points)
        lowest_now = std::min(lowest_now, scene.PointInWorld(p, t).z());
      CHECK(lowest_now >= -1e-9);
      lowest = std::min(lowest, lowest_now);
    }
    CHECK(lowest < 0.05);
  }
}

TEST_CASE("scene: depth back-projects onto the surface point the pixel shows") {
  const SynthScene scene(SmallKubric(7));
  for (int t : {0, 5, 11}) {
    std::vector<SurfacePoint> surface;
    const FrameData frame = scene.Render(t, &surface);
    const Camera& camera = scene.Cameras()[t];
    const Rigid3 world_from_cam = camera.WorldFromCam();
    for (int v = 0; v < frame.depth.rows; v += 3) {
      for (int u = 0; u < frame.depth.cols; u += 3) {
        const SurfacePoint& point = surface[static_cast<size_t>(v) * frame.depth.cols + u];
        REQUIRE(point.instance >= 0);  // the room encloses the camera: every ray hits
        CHECK(frame.mask.at<int32_t>(v, u) == point.instance);
        const double z = frame.depth.at<float>(v, u);
        REQUIRE(z > 0);
        const Eigen::Vector3d x_in_world = world_from_cam * camera.intrinsics.Unproject(u, v, z);
        CHECK((x_in_world - scene.PointInWorld(point, t)).norm() < 1e-5 * z);
        const cv::Vec3f n = frame.normals.at<cv::Vec3f>(v, u);
        CHECK(std::abs(cv::norm(n) - 1.0) < 1e-5);
      }
    }
  }
}

TEST_CASE("scene: a surface point is visible where it was rendered, and not through a blocker") {
  const SynthScene scene(SmallKubric(8));
  std::vector<SurfacePoint> surface;
  scene.Render(4, &surface);
  int occluded_found = 0;
  for (size_t p = 0; p < surface.size(); p += 11) {
    const PointObservation obs = scene.Observe(surface[p], 4);
    CHECK(obs.valid);
    // A pixel's own surface point projects onto that pixel centre and is visible there.
    const int u = static_cast<int>(p % 96), v = static_cast<int>(p / 96);
    CHECK(std::abs(obs.uv.x() - u) < 1e-6);
    CHECK(std::abs(obs.uv.y() - v) < 1e-6);
    CHECK_FALSE(obs.occluded);
    // The ground point behind an object pixel, on the same ray, is occluded by the object.
    if (surface[p].instance > 0) {
      const Eigen::Vector3d centre = scene.Cameras()[4].CentreInWorld();
      const Eigen::Vector3d ray = scene.PointInWorld(surface[p], 4) - centre;
      if (ray.z() < 0) {
        const SurfacePoint behind{0, centre - centre.z() / ray.z() * ray};
        const PointObservation hidden = scene.Observe(behind, 4);
        CHECK(hidden.valid);
        CHECK(hidden.occluded);
        ++occluded_found;
      }
    }
  }
  CHECK(occluded_found > 0);
}

TEST_CASE("scene: textures have enough gradient for a feature tracker") {
  for (uint64_t seed : {0, 1, 2}) {
    SynthOptions options = ParsePreset("kubric");
    options.seed = seed;
    options.num_frames = 1;
    const SynthScene scene(options);
    const FrameData frame = scene.Render(0);
    cv::Mat gray, gx, gy;
    cv::cvtColor(frame.rgb, gray, cv::COLOR_RGB2GRAY);
    gray.convertTo(gray, CV_32F);
    cv::Sobel(gray, gx, CV_32F, 1, 0);
    cv::Sobel(gray, gy, CV_32F, 0, 1);
    cv::Mat magnitude = cv::abs(gx) + cv::abs(gy);
    const double mean_all = cv::mean(magnitude)[0];
    const double mean_objects = cv::mean(magnitude, frame.mask > 0)[0];
    INFO("seed " << seed << ": mean |Sobel| " << mean_all << ", on objects " << mean_objects);
    CHECK(mean_all > 20.0);
    CHECK(mean_objects > 20.0);
  }
}

TEST_CASE("scene: invalid options are rejected with InvalidArgument") {
  SynthOptions options = SmallKubric(0);
  options.num_frames = 0;
  CHECK_THROWS_AS(SynthScene(options), InvalidArgument);
  options = SmallKubric(0);
  options.num_deformable = 0;
  CHECK_THROWS_AS(SynthScene(options), InvalidArgument);
}

TEST_CASE("scene: fractal noise lies in [0, 1] and fades to its mean when finer than a pixel") {
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d p(rng.Uniform(-50, 50), rng.Uniform(-50, 50), rng.Uniform(-50, 50));
    const double n = FractalNoise(p, 0.01, 7);
    CHECK(n >= 0.0);
    CHECK(n <= 1.0);
    CHECK(FractalNoise(p, 10.0, 7) == Approx(0.5));
  }
}

}  // namespace
}  // namespace lt3d::synth
