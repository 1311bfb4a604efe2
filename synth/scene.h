// A seeded synthetic 3D scene and its analytic ray caster: the project's embedded default data
// and main test fixture.
//
// World frame: z up, the ground is the plane z = 0, and four walls x = +-L, y = +-L enclose a
// square room (L = RoomHalfSize()), so every camera ray hits a surface. Objects (boxes, spheres,
// upright cylinders and deforming ellipsoid "blobs") translate along smooth bounded paths, spin,
// fall and bounce on the ground (or float, for FlyingThings3D-like scenes). The camera orbits the
// scene centre with a slow dolly and a small hand-held shake, looking at the centre.
//
// A surface point is named by a SurfacePoint: its instance (0 = ground and walls, k + 1 = object
// k) and its coordinates in the instance's own rest frame (world coordinates for the background;
// for objects, coordinates on the undeformed shape). A point keeps its SurfacePoint for the whole
// video: object k maps it to the world at frame t by
//   x_in_world = world_from_object(t) * (deform(t) .* x_in_object),
// where deform(t) is a per-axis stretch (1, 1, 1 for rigid objects).
//
// Depth is planar z in the camera frame (formats.md section 0). Ray directions are built with unit
// camera z, so the ray parameter of a hit is its planar depth. Pixel (u, v) is the ray through the
// pixel centre; the nearest pixel of a projection uv is floor(uv + 0.5).
//
// Visibility (the GT occlusion rule): a point is valid at frame t when it is in front of the camera
// and projects inside the image; a valid point is visible when the ray through its nearest pixel
// hits the same instance at a depth within 1% of the point's depth; otherwise it is occluded
// (something in front, or at a silhouette the pixel sees past it). Invalid points are occluded.
// Because the same CastPixel renders the depth maps, occlusion agrees with them exactly.
//
// Everything is a pure function of the options (seed included): rendering is thread-safe and gives
// the same bits on any thread count.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry.h"
#include "core/sequence.h"
#include "synth/options.h"
#include "synth/texture.h"

namespace lt3d::synth {

enum class ShapeKind { kBox, kSphere, kCylinder, kBlob };

// Relative depth tolerance of the visibility rule.
constexpr double kVisibilityDepthTolerance = 0.01;

struct SceneObject {
  ShapeKind shape = ShapeKind::kBox;
  // Box: half extents; sphere: (r, r, r); cylinder (axis z): (r, r, half height);
  // blob: rest radii of the ellipsoid.
  Eigen::Vector3d size = Eigen::Vector3d::Constant(0.5);
  Texture texture;

  // Horizontal path: centre + amplitude .* sin(omega * tau + phase), per axis.
  Eigen::Vector2d centre_xy = Eigen::Vector2d::Zero();
  Eigen::Vector2d amplitude_xy = Eigen::Vector2d::Zero();
  Eigen::Vector2d omega_xy = Eigen::Vector2d::Zero();
  Eigen::Vector2d phase_xy = Eigen::Vector2d::Zero();
  // Vertical motion. Falling objects: the start height of the lowest point above the ground and
  // the upward speed, bouncing with `restitution` and kicked back to at least `hop_speed` at each
  // bounce (so long videos keep moving). Floating objects: the centre's height is
  // z0 + amplitude_z * sin(omega_z * tau + phase_z).
  bool floating = false;
  double z0 = 1.0;
  double vz0 = 0.0;
  double restitution = 0.6;
  double hop_speed = 0.0;
  double amplitude_z = 0.0, omega_z = 0.0, phase_z = 0.0;
  // Orientation: object_rotation0 then a steady spin about `spin_axis` (object frame).
  Eigen::Quaterniond rotation0 = Eigen::Quaterniond::Identity();
  Eigen::Vector3d spin_axis = Eigen::Vector3d::UnitZ();
  double spin_rate = 0.0;  // rad/s
  // Blob deformation: stretch (sx, sy, 1 / (sx sy)) with s = 1 + a sin(omega tau + phase).
  double deform_amplitude = 0.0, deform_omega = 0.0;
  Eigen::Vector2d deform_phase = Eigen::Vector2d::Zero();
  // Radius of a sphere about the centre holding the shape in any pose and deformation.
  double bound_radius = 0.5;

  bool IsRigid() const { return shape != ShapeKind::kBlob; }
};

// An object's pose and deformation at one frame.
struct ObjectState {
  Rigid3 world_from_object;
  Eigen::Matrix3d object_from_world_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d deform = Eigen::Vector3d::Ones();
};

struct SurfacePoint {
  int instance = 0;  // 0 = background (ground, walls), k + 1 = object k
  Eigen::Vector3d x_in_object = Eigen::Vector3d::Zero();  // world coordinates for the background
};

struct SurfaceHit {
  bool hit = false;
  double depth = 0;  // planar z in the camera frame
  int surface = -1;  // 0 ground, 1-4 walls, 5 + k object k
  SurfacePoint point;
  Eigen::Vector3d x_in_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_in_world = Eigen::Vector3d::UnitZ();  // unit, towards the camera side
};

// Where a surface point is at one frame and whether the camera sees it (rule in the top comment).
struct PointObservation {
  Eigen::Vector3d x_in_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_in_cam = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv = Eigen::Vector2d::Constant(-1);  // (-1, -1) when behind the camera
  bool valid = false;
  bool occluded = true;
};

class SynthScene {
 public:
  // Builds the scene drawn from options.seed. Throws InvalidArgument when the options are invalid.
  explicit SynthScene(const SynthOptions& options);

  const SynthOptions& Options() const { return options_; }
  int NumFrames() const { return options_.num_frames; }
  int NumObjects() const { return static_cast<int>(objects_.size()); }
  const SceneObject& Object(int k) const { return objects_.at(k); }
  const ObjectState& State(int k, int t) const { return states_.at(Index(k, t)); }
  const std::vector<Camera>& Cameras() const { return cameras_; }
  double RoomHalfSize() const { return room_half_size_; }

  // The first surface along the ray through the centre of pixel (u, v) at frame t.
  SurfaceHit CastPixel(int t, int u, int v) const;
  Eigen::Vector3d PointInWorld(const SurfacePoint& point, int t) const;
  PointObservation Observe(const SurfacePoint& point, int t) const;

  // Renders frame t: RGB, depth (0 where no surface), instance mask, and world normals when
  // options.render_normals. When `surface` is given it receives each pixel's SurfacePoint
  // (row-major; instance -1 where no surface).
  FrameData Render(int t, std::vector<SurfacePoint>* surface = nullptr) const;

 private:
  size_t Index(int k, int t) const { return static_cast<size_t>(t) * objects_.size() + k; }
  ObjectState StateAt(const SceneObject& object, double tau) const;
  Camera CameraAt(double tau) const;
  SurfaceHit CastRay(int t, const Eigen::Vector3d& origin, const Eigen::Vector3d& ray) const;
  Eigen::Vector3d Shade(const SurfaceHit& hit,
                        const Eigen::Vector3d& ray_in_world,
                        double fx) const;

  SynthOptions options_;
  double room_half_size_ = 10.0;
  std::vector<SceneObject> objects_;
  std::vector<Texture> background_textures_;  // ground, then walls x = -L, +L, y = -L, +L
  Eigen::Vector3d light_in_world_ = Eigen::Vector3d::UnitZ();  // unit, towards the light
  // Camera path parameters.
  double orbit_radius_ = 7, orbit_height_ = 2.5, orbit_angle0_ = 0, orbit_speed_ = 0;
  double dolly_amplitude_ = 0, dolly_omega_ = 0, dolly_phase_ = 0;
  Eigen::Vector3d target_in_world_ = Eigen::Vector3d(0, 0, 0.6);
  Eigen::Matrix<double, 6, 2> shake_omega_ = Eigen::Matrix<double, 6, 2>::Zero();
  Eigen::Matrix<double, 6, 2> shake_phase_ = Eigen::Matrix<double, 6, 2>::Zero();

  std::vector<Camera> cameras_;  // per frame
  // Per frame, for casting rays.
  std::vector<Eigen::Matrix3d> world_from_cam_rotation_;
  std::vector<Eigen::Vector3d> cam_centre_in_world_;
  std::vector<ObjectState> states_;  // per frame and object
};

}  // namespace lt3d::synth
