// The synthetic data sets: sequences with GT 3D tracks (Kubric MOVi-like and PointOdyssey-like)
// and scene-flow pairs (FlyingThings3D-like), drawn from a seeded SynthScene (synth/scene.h holds
// the scene conventions and the visibility rule).
//
// Tracks follow core/tracks.h: xyz in the world frame, uv in pixels (OpenCV centre convention),
// valid = in front of the camera and inside the image, occluded = not visible (invalid points are
// occluded; behind the camera their uv is (-1, -1)). Each track is a surface point fixed in its
// object's rest frame (background points are static), sampled where it is visible: at a random
// frame for QueryMode::kStrided, at frame 0 for QueryMode::kFirst. The query holds the track's own
// xyz and uv at the query frame.
//
// Scene flow, per consecutive frame pair (t, t + 1), in the FlyingThings3D convention:
//   pc1  = frame t's pixels back-projected with their depth, in camera t's frame;
//   flow = (the same surface point at t + 1, in camera t + 1's frame) - pc1, so a static point's
//          flow is the camera motion: pc1 + flow = cam_{t+1}_from_world * world_from_cam_t * pc1;
//   pc2  = frame t + 1's pixels back-projected, in camera t + 1's frame (pc1 + flow lies on it
//          where valid, but the clouds are not index-aligned);
//   valid = the pc1 point is visible at t + 1 (the visibility rule);
//   rgb1 / rgb2 = the pixels' colours in [0, 1].
#pragma once

#include <vector>

#include "core/sequence.h"
#include "core/tracks.h"
#include "synth/options.h"
#include "synth/scene.h"

namespace lt3d::synth {

// The GT tracks of a scene: options.num_tracks tracks, a share object_track_fraction of them
// started on objects when an object is in view, queries by options.query_mode. When `points` is
// given it receives each track's SurfacePoint (its instance tells object from background).
TrackSet GenerateTracks(const SynthScene& scene, std::vector<SurfacePoint>* points = nullptr);

// A sequence named options.SequenceName() with source format "synth", per-frame cameras and GT
// tracks. Frames are rendered on demand by its FrameSource (thread-safe, deterministic), so a
// long sequence never sits in memory.
Sequence GenerateSequence(const SynthOptions& options);

// One pair per consecutive frame pair (num_frames - 1 of them), named "<sequence>/<t>" with t
// zero-padded to 4 digits. With options.flow_points > 0 each cloud is a random subset of that many
// points (all of them when fewer exist); with options.flow_drop_occluded pc1 keeps only valid
// points (like the HPLFlowNet-processed FlyingThings3D).
std::vector<SceneFlowPair> GenerateSceneFlowPairs(const SynthOptions& options);

}  // namespace lt3d::synth
