// Options of the synthetic scene generator and its presets. A preset fixes the style of scene
// (Kubric MOVi-like clips, PointOdyssey-like long videos, FlyingThings3D-like scene-flow pairs);
// every field can still be changed after ParsePreset. Data specs name a scene as
// `synth:PRESET:SEED` (the `synth:` prefix and the seed are optional, seed 0 by default).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/tracks.h"

namespace lt3d::synth {

struct SynthOptions {
  std::string preset = "kubric";  // names the sequence: "<preset>_seed<seed>"
  uint64_t seed = 0;

  // Video.
  int num_frames = 24;
  int width = 256;
  int height = 256;
  double fps = 12;
  // fx = fy = focal_per_width * width; the principal point is the image centre.
  double focal_per_width = 35.0 / 32.0;

  // Scene content.
  int min_objects = 3;
  int max_objects = 10;
  int num_deformable = 1;         // how many of the objects are deforming blobs (at least 1)
  bool floating_objects = false;  // no gravity: objects drift in the air (FlyingThings3D style)
  double motion_scale = 1.0;      // multiplies object speeds and spin rates

  // Camera path: an orbit around the scene centre, with a slow dolly and a small shake.
  double camera_orbit_speed = 0.25;  // rad/s, the sign is random per scene
  double camera_shake_m = 0.015;     // amplitude of the hand-held shake

  // Ground-truth tracks.
  int num_tracks = 256;
  QueryMode query_mode = QueryMode::kStrided;  // kStrided: random visible frame; kFirst: frame 0
  double object_track_fraction = 0.5;  // share of tracks started on objects (when one is in view)

  // Rendering.
  bool render_normals = true;

  // Scene flow (GenerateSceneFlowPairs): points per cloud (0 = every pixel with a surface), and
  // whether pc1 keeps only points whose surface is visible again in the next frame.
  int flow_points = 8192;
  bool flow_drop_occluded = true;

  // Empty when the options are usable, else what is wrong.
  std::string Validate() const;
  // "<preset>_seed<seed>".
  std::string SequenceName() const;
  // The camera of every frame: fx = fy = focal_per_width * width, (cx, cy) = the image centre.
  Intrinsics CameraIntrinsics() const;
};

// The preset names ParsePreset accepts: "kubric", "odyssey", "flyingthings".
std::vector<std::string> PresetNames();

// The defaults of a preset (seed 0). Throws InvalidArgument for an unknown name.
//   kubric:       24 frames, 256x256 at 12 fps, 3-10 falling objects, 256 queries over all frames.
//   odyssey:      300 frames, 480x270 at 30 fps (fx = 0.6 W like PointOdyssey's 576 at 960),
//                 hopping objects and 2 deforming blobs, 256 queries at frame 0.
//   flyingthings: 5 frames (4 pairs), 960x540, fx = 1050, floating fast objects, 8192 points.
SynthOptions ParsePreset(const std::string& name);

// Options for a data spec "PRESET[:SEED]" or "synth:PRESET[:SEED]", e.g. "kubric:7".
SynthOptions OptionsForSpec(const std::string& spec);

}  // namespace lt3d::synth
