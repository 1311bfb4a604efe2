// The back-projection step of LiftTracks (lifting/lift.h) over runs of consecutive points of a
// track-major N*T array, exposed so that its AVX2 path can be tested against the scalar one.
// x_in_world = world_from_cam * (z * K^-1 [u, v, 1]^T), in double, with exactly the operations of
// Intrinsics::Unproject and Rigid3::operator* (Eigen's quaternion rotation, two cross products),
// so that both paths give the same bits as the library's other back-projections. The AVX2 path is
// chosen at run time (core/simd.h: the CPU has it and LT3D_SIMD is not sse2); it has no FMA, so
// nothing is contracted.
#pragma once

#include <cstddef>
#include <vector>

#include "core/geometry.h"
#include "lifting/depth_sampling.h"
#include "lifting/lift.h"

namespace lt3d {

// Each frame's camera, as used by BackProjectRun: the scalar path's Intrinsics and
// world_from_cam, and the same numbers as arrays of doubles whose entry t is frame
// t mod num_frames for t < num_frames + 3, so that 4 consecutive points load their cameras
// with one contiguous load even where a track's run wraps to the next track.
struct LiftCameras {
  int num_frames = 0;
  std::vector<Intrinsics> intrinsics;
  std::vector<Rigid3> world_from_cam;
  std::vector<double> fx, fy, cx, cy, qx, qy, qz, qw, tx, ty, tz;

  explicit LiftCameras(const std::vector<Camera>& cams);
};

// Points k = 0 .. n-1 of frames (t0 + k) mod num_frames, t0 in [0, num_frames): writes
// xyz[3k .. 3k+2] (world frame, float) from uv[2k], uv[2k+1] and z[k]; all three NaN where u, v
// or z is not finite, and then origin[k] = DepthOrigin::kNone (origin is not touched elsewhere).
void BackProjectRun(const LiftCameras& cams,
                    int t0,
                    const float* uv,
                    const float* z,
                    size_t n,
                    float* xyz,
                    DepthOrigin* origin,
                    KernelPath path = KernelPath::kAuto);

}  // namespace lt3d
