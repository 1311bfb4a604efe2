// Lifting 2D point tracks to 3D with a sequence's depth maps and cameras (protocols.md, "Lifting
// 2D tracks to 3D"): the "2D-lifted" baselines of the seed paper.
//
// For each track and frame:
// 1. where the 2D source says the point is visible, sample the depth map at its pixel
//    (lifting/depth_sampling.h: bilinear, nearest or edge-aware, invalid depth never used); the
//    edge-aware mode's previous depth is the track's last sampled point expressed in the current
//    camera, so that camera motion does not read as a depth change;
// 2. where it is occluded, or visible without a valid depth, interpolate the depth linearly in
//    time between the nearest sampled frames before and after, holding it constant past the
//    first and last sampled frame (the depth at an occluded pixel belongs to the occluder);
// 3. back-project with that frame's K and cam_from_world (lifting/projection.h).
// A track with no sampled frame at all has no depth: its points are NaN and counted as such,
// never placed at z = 0.
//
// Frames are read through Sequence::Frame, each exactly once, a bounded number at a time
// (LiftOptions::frames_in_flight), so long sequences never sit in memory. Sampling runs in parallel
// over tracks and frames are consumed in time order, so results are bit-identical on any thread
// count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "core/tracks.h"
#include "lifting/depth_sampling.h"

namespace lt3d {

// Where a lifted point's depth came from.
enum class DepthOrigin : uint8_t {
  kSampled = 0,       // read from this frame's depth map
  kInterpolated = 1,  // linear in time between two sampled frames of the track
  kHeld = 2,          // before the track's first or after its last sampled frame: held constant
  kNone = 3,          // the track has no sampled frame, or the pixel is not finite
};

struct LiftOptions {
  DepthSampleOptions sampling;
  // Frames loaded concurrently; 0 = the number of worker threads. Bounds memory to this many
  // depth maps.
  int frames_in_flight = 0;

  std::string Validate() const;
};

struct LiftStats {
  long num_points = 0;            // N*T
  long num_visible = 0;           // points the 2D source marks visible
  long num_sampled = 0;           // visible points with a valid depth at their pixel
  long num_visible_no_depth = 0;  // visible points without one (filled in time)
  long num_interpolated = 0;      // DepthOrigin::kInterpolated
  long num_held = 0;              // DepthOrigin::kHeld
  long num_no_depth = 0;          // DepthOrigin::kNone
  long num_at_discontinuity = 0;  // edge-aware: sampled points whose 4 pixels straddle an edge

  // One line: "lifted 10240 points (visible 9000: sampled 8990, no depth 10); interpolated ...".
  std::string Summary() const;
};

struct LiftResult {
  // Prediction-compatible: xyz in the world frame (NaN where DepthOrigin::kNone), uv, occluded,
  // valid and queries copied from the 2D source, query_xyz the lifted point at the query frame.
  TrackSet tracks;
  std::vector<float> z_in_cam;      // N*T planar depth used for each point (NaN: none)
  std::vector<DepthOrigin> origin;  // N*T
  LiftStats stats;

  // The lifted tracks as a tracker output (no occlusion scores), e.g. method "cotracker+bilinear".
  Prediction AsPrediction(const std::string& method) const;
};

// Lifts `tracks_2d` (uses uv, occluded, valid and queries) with seq's depth maps and cameras.
// Throws InvalidArgument when the frame counts differ, an option is invalid, or a frame's depth
// map is missing, not CV_32FC1 or not the size of that frame's camera.
LiftResult LiftTracks(const Sequence& seq, const TrackSet& tracks_2d, const LiftOptions& options);

// Step 2 for one track of T frames: fills z[t] wherever sampled[t] is 0 and sets origin[t].
// z[t] is read only where sampled[t] is 1.
void InterpolateDepthOverTime(int num_frames,
                              const uint8_t* sampled,
                              float* z,
                              DepthOrigin* origin);

}  // namespace lt3d
