#include "synth/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/error.h"
#include "core/parallel.h"

namespace lt3d::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.81;  // m/s^2
constexpr double kMinDepth = 1e-6;
constexpr uint64_t kSceneSalt = 0x5343454e45ULL;  // "SCENE"
constexpr int kFirstObjectSurface = 5;

Eigen::Vector3d RandomUnitVector(Rng& rng) {
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  } while (v.squaredNorm() > 1 || v.squaredNorm() < 1e-4);
  return v.normalized();
}

// Height above the ground of a falling object's lowest point at object time `tau`: ballistic
// flight from (z0, vz0), bouncing on the ground.
double FallingClearance(const SceneObject& object, double tau) {
  double z = object.z0, v = object.vz0, remaining = tau;
  while (true) {
    const double until_ground = (v + std::sqrt(v * v + 2 * kGravity * z)) / kGravity;
    if (until_ground >= remaining)
      return z + v * remaining - 0.5 * kGravity * remaining * remaining;
    remaining -= until_ground;
    const double impact_speed = kGravity * until_ground - v;
    v = std::max(object.restitution * impact_speed, object.hop_speed);
    z = 0;
    if (v < 1e-3) return 0;  // at rest
  }
}

// How far the posed, deformed shape reaches below its centre (its support along -z).
double ReachBelowCentre(const SceneObject& object,
                        const Eigen::Matrix3d& world_from_object_rotation,
                        const Eigen::Vector3d& deform) {
  // Row z of the rotation: the world z axis in object coordinates.
  const Eigen::Vector3d up_in_object = world_from_object_rotation.row(2).transpose();
  switch (object.shape) {
    case ShapeKind::kBox:
      return object.size.dot(up_in_object.cwiseAbs());
    case ShapeKind::kSphere:
    case ShapeKind::kBlob:
      return object.size.cwiseProduct(deform).cwiseProduct(up_in_object).norm();
    case ShapeKind::kCylinder: {
      const double axial = std::abs(up_in_object.z());
      return object.size.x() * std::sqrt(std::max(0.0, 1 - axial * axial)) +
             object.size.z() * axial;
    }
  }
  return object.bound_radius;
}

// Ray (o + lambda d) against a canonical shape in its object frame, stretched by `deform`.
// On a hit in front of the origin, sets the ray parameter and the object-frame outward normal.
bool IntersectShape(const SceneObject& object,
                    const Eigen::Vector3d& deform,
                    const Eigen::Vector3d& o,
                    const Eigen::Vector3d& d,
                    double* lambda,
                    Eigen::Vector3d* normal) {
  switch (object.shape) {
    case ShapeKind::kSphere:
    case ShapeKind::kBlob: {
      const Eigen::Vector3d radii = object.size.cwiseProduct(deform);
      const Eigen::Vector3d os = o.cwiseQuotient(radii), ds = d.cwiseQuotient(radii);
      const double a = ds.squaredNorm(), b = os.dot(ds), c = os.squaredNorm() - 1;
      const double disc = b * b - a * c;
      if (disc < 0) return false;
      const double l = (-b - std::sqrt(disc)) / a;
      if (l <= kMinDepth) return false;
      *lambda = l;
      *normal = (o + l * d).cwiseQuotient(radii.cwiseProduct(radii)).normalized();
      return true;
    }
    case ShapeKind::kBox: {
      const Eigen::Vector3d& h = object.size;
      double near = -std::numeric_limits<double>::infinity();
      double far = std::numeric_limits<double>::infinity();
      int near_axis = -1;
      for (int i = 0; i < 3; ++i) {
        if (std::abs(d[i]) < 1e-15) {
          if (std::abs(o[i]) > h[i]) return false;
          continue;
        }
        double t0 = (-h[i] - o[i]) / d[i], t1 = (h[i] - o[i]) / d[i];
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > near) {
          near = t0;
          near_axis = i;
        }
        far = std::min(far, t1);
      }
      if (near > far || near <= kMinDepth || near_axis < 0) return false;
      *lambda = near;
      *normal = Eigen::Vector3d::Zero();
      (*normal)[near_axis] = d[near_axis] > 0 ? -1.0 : 1.0;
      return true;
    }
    case ShapeKind::kCylinder: {
      const double r = object.size.x(), half_height = object.size.z();
      double best = std::numeric_limits<double>::infinity();
      Eigen::Vector3d best_normal = Eigen::Vector3d::Zero();
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a > 1e-15) {
        const double b = o.x() * d.x() + o.y() * d.y();
        const double c = o.x() * o.x() + o.y() * o.y() - r * r;
        const double disc = b * b - a * c;
        if (disc >= 0) {
          const double l = (-b - std::sqrt(disc)) / a;
          const double z = o.z() + l * d.z();
          if (l > kMinDepth && std::abs(z) <= half_height) {
            best = l;
            best_normal = Eigen::Vector3d(o.x() + l * d.x(), o.y() + l * d.y(), 0) / r;
          }
        }
      }
      if (std::abs(d.z()) > 1e-15) {
        // Only the cap facing the ray can be an entry point.
        const double cap_z = d.z() > 0 ? -half_height : half_height;
        const double l = (cap_z - o.z()) / d.z();
        const double x = o.x() + l * d.x(), y = o.y() + l * d.y();
        if (l > kMinDepth && l < best && x * x + y * y <= r * r) {
          best = l;
          best_normal = Eigen::Vector3d(0, 0, d.z() > 0 ? -1.0 : 1.0);
        }
      }
      if (!std::isfinite(best)) return false;
      *lambda = best;
      *normal = best_normal;
      return true;
    }
  }
  return false;
}

}  // namespace

SynthScene::SynthScene(const SynthOptions& options) : options_(options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "synth options: {}", why);
  Rng rng(DeriveSeed(options.seed, kSceneSalt));

  // Background: a checkered ground with 0.7-1.4 m tiles and coarser patterns on the walls.
  Texture ground = Texture::Random(rng, true);
  ground.pattern = Pattern::kChecker;
  ground.frequency = rng.Uniform(0.7, 1.4);
  background_textures_.push_back(ground);
  for (int wall = 0; wall < 4; ++wall) {
    Texture texture = Texture::Random(rng, true);
    texture.frequency = rng.Uniform(0.5, 2.0);
    texture.noise_frequency = rng.Uniform(1.5, 4.0);
    background_textures_.push_back(texture);
  }
  const double light_elevation = rng.Uniform(35, 70) * kPi / 180;
  const double light_azimuth = rng.Uniform(0, 2 * kPi);
  light_in_world_ = Eigen::Vector3d(std::cos(light_elevation) * std::cos(light_azimuth),
                                    std::cos(light_elevation) * std::sin(light_azimuth),
                                    std::sin(light_elevation));

  // Objects: the blobs first, then random rigid shapes, in a shuffled order.
  const int count = rng.UniformInt(options.min_objects, options.max_objects);
  std::vector<ShapeKind> shapes(count, ShapeKind::kBlob);
  for (int k = options.num_deformable; k < count; ++k) {
    shapes[k] = static_cast<ShapeKind>(rng.UniformInt(0, 2));
  }
  for (int k = count - 1; k > 0; --k) std::swap(shapes[k], shapes[rng.UniformInt(0, k)]);
  for (ShapeKind shape : shapes) {
    SceneObject object;
    object.shape = shape;
    switch (shape) {
      case ShapeKind::kBox:
        object.size =
            Eigen::Vector3d(rng.Uniform(0.2, 0.6), rng.Uniform(0.2, 0.6), rng.Uniform(0.2, 0.6));
        object.bound_radius = object.size.norm();
        break;
      case ShapeKind::kSphere:
        object.size = Eigen::Vector3d::Constant(rng.Uniform(0.25, 0.6));
        object.bound_radius = object.size.x();
        break;
      case ShapeKind::kCylinder: {
        const double r = rng.Uniform(0.2, 0.45);
        object.size = Eigen::Vector3d(r, r, rng.Uniform(0.25, 0.6));
        object.bound_radius = std::hypot(r, object.size.z());
        break;
      }
      case ShapeKind::kBlob: {
        object.size =
            Eigen::Vector3d(rng.Uniform(0.3, 0.55), rng.Uniform(0.3, 0.55), rng.Uniform(0.3, 0.55));
        object.deform_amplitude = rng.Uniform(0.12, 0.25);
        object.deform_omega = rng.Uniform(2.0, 5.0);
        object.deform_phase = Eigen::Vector2d(rng.Uniform(0, 2 * kPi), rng.Uniform(0, 2 * kPi));
        // The z stretch 1 / (sx sy) peaks at 1 / (1 - a)^2.
        const double max_stretch = 1.0 / std::pow(1.0 - object.deform_amplitude, 2);
        object.bound_radius = object.size.maxCoeff() * max_stretch;
        break;
      }
    }
    object.texture = Texture::Random(rng, false);
    // Centres within 1.5 m of the scene centre, swinging by up to 1.5 m per axis: objects cross
    // each other's paths and stay well inside the camera orbit.
    const double centre_r = 1.5 * std::sqrt(rng.Uniform()), centre_angle = rng.Uniform(0, 2 * kPi);
    object.centre_xy =
        Eigen::Vector2d(centre_r * std::cos(centre_angle), centre_r * std::sin(centre_angle));
    object.amplitude_xy = Eigen::Vector2d(rng.Uniform(0.3, 1.5), rng.Uniform(0.3, 1.5));
    object.omega_xy =
        Eigen::Vector2d(rng.Sign() * rng.Uniform(0.3, 0.9), rng.Sign() * rng.Uniform(0.3, 0.9));
    object.phase_xy = Eigen::Vector2d(rng.Uniform(0, 2 * kPi), rng.Uniform(0, 2 * kPi));
    object.floating = options.floating_objects;
    if (object.floating) {
      object.amplitude_z = rng.Uniform(0.2, 0.6);
      object.z0 = object.bound_radius + object.amplitude_z + rng.Uniform(0.1, 2.0);
      object.omega_z = rng.Sign() * rng.Uniform(0.4, 1.2);
      object.phase_z = rng.Uniform(0, 2 * kPi);
    } else {
      object.z0 = rng.Uniform(0.3, 2.5);
      object.vz0 = rng.Uniform(-1.0, 2.0);
      object.restitution = rng.Uniform(0.5, 0.75);
      object.hop_speed = rng.Uniform(1.0, 2.5);
    }
    object.rotation0 =
        Eigen::Quaterniond(Eigen::AngleAxisd(rng.Uniform(0, 2 * kPi), RandomUnitVector(rng)));
    object.spin_axis = RandomUnitVector(rng);
    object.spin_rate = rng.Sign() * rng.Uniform(0.5, 3.0);
    objects_.push_back(object);
  }

  // Camera orbit: 6-8 m from the centre (objects stay within about 4.7 m of it), 2.5-4.5 m high,
  // looking down on the objects like the Kubric MOVi cameras.
  orbit_radius_ = rng.Uniform(6.0, 8.0);
  orbit_height_ = rng.Uniform(2.5, 4.5);
  orbit_angle0_ = rng.Uniform(0, 2 * kPi);
  orbit_speed_ = rng.Sign() * options.camera_orbit_speed * rng.Uniform(0.7, 1.3);
  dolly_amplitude_ = rng.Uniform(0.3, 0.8);
  dolly_omega_ = rng.Uniform(0.1, 0.3);
  dolly_phase_ = rng.Uniform(0, 2 * kPi);
  // Look at the middle of where the objects are: near the ground, or mid-air when they float.
  const double target_z = options.floating_objects ? rng.Uniform(1.5, 2.2) : rng.Uniform(0.4, 0.8);
  target_in_world_ = Eigen::Vector3d(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), target_z);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 2; ++j) {
      shake_omega_(i, j) = 2 * kPi * rng.Uniform(0.7, 2.5);
      shake_phase_(i, j) = rng.Uniform(0, 2 * kPi);
    }
  }

  const int num_frames = options.num_frames;
  cameras_.resize(num_frames);
  world_from_cam_rotation_.resize(num_frames);
  cam_centre_in_world_.resize(num_frames);
  states_.resize(static_cast<size_t>(num_frames) * objects_.size());
  ParallelFor(0, num_frames, [&](std::ptrdiff_t t) {
    const double tau = static_cast<double>(t) / options_.fps;
    cameras_[t] = CameraAt(tau);
    world_from_cam_rotation_[t] =
        cameras_[t].cam_from_world.rotation.conjugate().toRotationMatrix();
    cam_centre_in_world_[t] = cameras_[t].CentreInWorld();
    for (int k = 0; k < NumObjects(); ++k) {
      states_[Index(k, static_cast<int>(t))] = StateAt(objects_[k], tau);
    }
  });
}

ObjectState SynthScene::StateAt(const SceneObject& object, double tau) const {
  const double s = tau * options_.motion_scale;  // object time
  ObjectState state;
  Eigen::Vector3d centre;
  centre.x() = object.centre_xy.x() +
               object.amplitude_xy.x() * std::sin(object.omega_xy.x() * s + object.phase_xy.x());
  centre.y() = object.centre_xy.y() +
               object.amplitude_xy.y() * std::sin(object.omega_xy.y() * s + object.phase_xy.y());
  const Eigen::Quaterniond rotation =
      object.rotation0 *
      Eigen::Quaterniond(Eigen::AngleAxisd(object.spin_rate * s, object.spin_axis));
  if (!object.IsRigid()) {
    const double sx =
        1 + object.deform_amplitude * std::sin(object.deform_omega * s + object.deform_phase.x());
    const double sy =
        1 + object.deform_amplitude * std::sin(object.deform_omega * s + object.deform_phase.y());
    state.deform = Eigen::Vector3d(sx, sy, 1.0 / (sx * sy));
  }
  if (object.floating) {
    centre.z() = object.z0 + object.amplitude_z * std::sin(object.omega_z * s + object.phase_z);
  } else {
    // The lowest point follows the ballistic path, so the shape touches the ground at each
    // bounce whatever its pose.
    centre.z() = FallingClearance(object, s) +
                 ReachBelowCentre(object, rotation.toRotationMatrix(), state.deform);
  }
  state.world_from_object = Rigid3(rotation, centre);
  state.object_from_world_rotation =
      state.world_from_object.rotation.conjugate().toRotationMatrix();
  return state;
}

Camera SynthScene::CameraAt(double tau) const {
  Eigen::Matrix<double, 6, 1> shake;
  for (int i = 0; i < 6; ++i) {
    shake[i] = 0.5 * options_.camera_shake_m *
               (std::sin(shake_omega_(i, 0) * tau + shake_phase_(i, 0)) +
                std::sin(shake_omega_(i, 1) * tau + shake_phase_(i, 1)));
  }
  const double angle = orbit_angle0_ + orbit_speed_ * tau;
  const double radius =
      orbit_radius_ + dolly_amplitude_ * std::sin(dolly_omega_ * tau + dolly_phase_);
  const double height = orbit_height_ + 0.3 * dolly_amplitude_ *
                                            std::sin(1.7 * dolly_omega_ * tau + 2 * dolly_phase_);
  const Eigen::Vector3d centre_in_world =
      Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle), height) + shake.head<3>();
  // The look-at point shakes 3x more than the centre: the jitter of a hand-held camera is mostly
  // rotation.
  const Eigen::Vector3d target_in_world = target_in_world_ + 3.0 * shake.tail<3>();
  Camera camera;
  camera.intrinsics = options_.CameraIntrinsics();
  camera.cam_from_world =
      LookAtCamFromWorld(centre_in_world, target_in_world, Eigen::Vector3d::UnitZ());
  return camera;
}

SurfaceHit SynthScene::CastPixel(int t, int u, int v) const {
  const Camera& camera = cameras_[t];
  const Intrinsics& k = camera.intrinsics;
  const Eigen::Vector3d ray_in_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
  return CastRay(t, cam_centre_in_world_[t], world_from_cam_rotation_[t] * ray_in_cam);
}

SurfaceHit SynthScene::CastRay(int t,
                               const Eigen::Vector3d& origin,
                               const Eigen::Vector3d& ray) const {
  SurfaceHit best;
  double best_lambda = std::numeric_limits<double>::infinity();
  int best_surface = -1;
  Eigen::Vector3d best_normal = Eigen::Vector3d::Zero();
  const auto consider_plane = [&](double lambda, int surface, const Eigen::Vector3d& normal) {
    if (lambda > kMinDepth && lambda < best_lambda) {
      best_lambda = lambda;
      best_surface = surface;
      best_normal = normal;
    }
  };
  const double l = room_half_size_;
  if (ray.z() < 0) consider_plane(-origin.z() / ray.z(), 0, Eigen::Vector3d::UnitZ());
  if (ray.x() < 0) consider_plane((-l - origin.x()) / ray.x(), 1, Eigen::Vector3d::UnitX());
  if (ray.x() > 0) consider_plane((l - origin.x()) / ray.x(), 2, -Eigen::Vector3d::UnitX());
  if (ray.y() < 0) consider_plane((-l - origin.y()) / ray.y(), 3, Eigen::Vector3d::UnitY());
  if (ray.y() > 0) consider_plane((l - origin.y()) / ray.y(), 4, -Eigen::Vector3d::UnitY());

  const double ray_norm2 = ray.squaredNorm();
  Eigen::Vector3d best_x_in_object = Eigen::Vector3d::Zero();
  for (int k = 0; k < NumObjects(); ++k) {
    const SceneObject& object = objects_[k];
    const ObjectState& state = states_[Index(k, t)];
    // Bounding-sphere rejection before transforming the ray.
    const Eigen::Vector3d to_centre = state.world_from_object.translation - origin;
    const double along = to_centre.dot(ray);
    const double miss2 = to_centre.squaredNorm() - along * along / ray_norm2;
    const double bound2 = object.bound_radius * object.bound_radius;
    if (miss2 > bound2) continue;
    if ((along - std::sqrt(bound2 * ray_norm2)) / ray_norm2 >= best_lambda) continue;
    const Eigen::Vector3d o_in_object = state.object_from_world_rotation * (-to_centre);
    const Eigen::Vector3d d_in_object = state.object_from_world_rotation * ray;
    double lambda = 0;
    Eigen::Vector3d normal_in_object;
    if (!IntersectShape(object, state.deform, o_in_object, d_in_object, &lambda, &normal_in_object))
      continue;
    if (lambda >= best_lambda) continue;
    best_lambda = lambda;
    best_surface = kFirstObjectSurface + k;
    best_normal = state.world_from_object.rotation * normal_in_object;
    best_x_in_object = (o_in_object + lambda * d_in_object).cwiseQuotient(state.deform);
  }
  if (best_surface < 0) return best;
  best.hit = true;
  best.depth = best_lambda;
  best.surface = best_surface;
  best.x_in_world = origin + best_lambda * ray;
  best.normal_in_world = best_normal.normalized();
  if (best_surface >= kFirstObjectSurface) {
    best.point.instance = best_surface - kFirstObjectSurface + 1;
    best.point.x_in_object = best_x_in_object;
  } else {
    best.point.instance = 0;
    best.point.x_in_object = best.x_in_world;
  }
  return best;
}

Eigen::Vector3d SynthScene::PointInWorld(const SurfacePoint& point, int t) const {
  if (point.instance == 0) return point.x_in_object;
  const ObjectState& state = State(point.instance - 1, t);
  return state.world_from_object * point.x_in_object.cwiseProduct(state.deform);
}

PointObservation SynthScene::Observe(const SurfacePoint& point, int t) const {
  PointObservation obs;
  const Camera& camera = cameras_.at(t);
  obs.x_in_world = PointInWorld(point, t);
  obs.x_in_cam = camera.cam_from_world * obs.x_in_world;
  if (obs.x_in_cam.z() <= kMinDepth) return obs;
  obs.uv = camera.intrinsics.Project(obs.x_in_cam);
  obs.valid = camera.intrinsics.InImage(obs.uv.x(), obs.uv.y());
  if (!obs.valid) return obs;
  const int u = static_cast<int>(std::floor(obs.uv.x() + 0.5));
  const int v = static_cast<int>(std::floor(obs.uv.y() + 0.5));
  const SurfaceHit hit = CastPixel(t, u, v);
  const double z = obs.x_in_cam.z();
  obs.occluded = !(hit.hit && hit.point.instance == point.instance &&
                   std::abs(hit.depth - z) <= kVisibilityDepthTolerance * z);
  return obs;
}

Eigen::Vector3d SynthScene::Shade(const SurfaceHit& hit,
                                  const Eigen::Vector3d& ray_in_world,
                                  double fx) const {
  const Eigen::Vector3d view = -ray_in_world.normalized();
  const double facing = std::abs(hit.normal_in_world.dot(view));
  // Metres per pixel on the surface; grazing views spread a pixel over more surface.
  const double footprint = hit.depth / fx / std::max(facing, 0.15);
  Eigen::Vector3d albedo;
  if (hit.surface >= kFirstObjectSurface) {
    albedo = objects_[hit.surface - kFirstObjectSurface].texture.Albedo(hit.point.x_in_object,
                                                                        footprint);
  } else {
    // Planar coordinates of the ground (x, y) and of each wall (along the wall, z).
    const Eigen::Vector3d& x = hit.x_in_world;
    const Eigen::Vector3d planar = hit.surface == 0   ? Eigen::Vector3d(x.x(), x.y(), 0)
                                   : hit.surface <= 2 ? Eigen::Vector3d(x.y(), x.z(), 0)
                                                      : Eigen::Vector3d(x.x(), x.z(), 0);
    albedo = background_textures_[hit.surface].Albedo(planar, footprint);
  }
  // Lambertian sun plus a little ambient and camera-side fill so no face is black.
  const double sun = std::max(0.0, hit.normal_in_world.dot(light_in_world_));
  return albedo * (0.3 + 0.55 * sun + 0.25 * facing);
}

FrameData SynthScene::Render(int t, std::vector<SurfacePoint>* surface) const {
  LT3D_ASSERT(t >= 0 && t < NumFrames());
  const int w = options_.width, h = options_.height;
  FrameData frame;
  frame.rgb = cv::Mat(h, w, CV_8UC3);
  frame.depth = cv::Mat(h, w, CV_32FC1);
  frame.mask = cv::Mat(h, w, CV_32SC1);
  if (options_.render_normals) frame.normals = cv::Mat(h, w, CV_32FC3);
  if (surface != nullptr)
    surface->assign(static_cast<size_t>(w) * h, SurfacePoint{-1, Eigen::Vector3d::Zero()});
  const Camera& camera = cameras_[t];
  ParallelFor(0, h, [&](std::ptrdiff_t row) {
    const int v = static_cast<int>(row);
    auto* rgb = frame.rgb.ptr<cv::Vec3b>(v);
    auto* depth = frame.depth.ptr<float>(v);
    auto* mask = frame.mask.ptr<int32_t>(v);
    auto* normals = options_.render_normals ? frame.normals.ptr<cv::Vec3f>(v) : nullptr;
    for (int u = 0; u < w; ++u) {
      const SurfaceHit hit = CastPixel(t, u, v);
      if (!hit.hit) {
        rgb[u] = cv::Vec3b(0, 0, 0);
        depth[u] = 0;
        mask[u] = 0;
        if (normals) normals[u] = cv::Vec3f(0, 0, 0);
        continue;
      }
      const Eigen::Vector3d ray = hit.x_in_world - cam_centre_in_world_[t];
      const Eigen::Vector3d colour = Shade(hit, ray, camera.intrinsics.fx);
      for (int c = 0; c < 3; ++c) {
        rgb[u][c] = static_cast<uint8_t>(std::lround(255.0 * std::clamp(colour[c], 0.0, 1.0)));
      }
      depth[u] = static_cast<float>(hit.depth);
      mask[u] = hit.point.instance;
      if (normals) {
        normals[u] = cv::Vec3f(static_cast<float>(hit.normal_in_world.x()),
                               static_cast<float>(hit.normal_in_world.y()),
                               static_cast<float>(hit.normal_in_world.z()));
      }
      if (surface != nullptr) (*surface)[static_cast<size_t>(v) * w + u] = hit.point;
    }
  });
  return frame;
}

}  // namespace lt3d::synth
