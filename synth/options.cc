#include "synth/options.h"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "core/error.h"

namespace lt3d::synth {

std::string SynthOptions::Validate() const {
  if (num_frames < 1) return fmt::format("num_frames must be at least 1 (got {})", num_frames);
  if (width < 8 || height < 8 || width > 8192 || height > 8192) {
    return fmt::format("image size must be within 8x8 and 8192x8192 (got {}x{})", width, height);
  }
  if (!(std::isfinite(fps) && fps > 0)) return fmt::format("fps must be positive (got {})", fps);
  if (!(std::isfinite(focal_per_width) && focal_per_width > 0)) {
    return fmt::format("focal_per_width must be positive (got {})", focal_per_width);
  }
  if (min_objects < 1 || max_objects < min_objects || max_objects > 64) {
    return fmt::format(
        "object count range [{}, {}] must satisfy 1 <= min <= max <= 64", min_objects, max_objects);
  }
  if (num_deformable < 1 || num_deformable > min_objects) {
    return fmt::format(
        "num_deformable must be in [1, min_objects = {}] (got {})", min_objects, num_deformable);
  }
  if (!(std::isfinite(motion_scale) && motion_scale >= 0 && motion_scale <= 10)) {
    return fmt::format("motion_scale must be in [0, 10] (got {})", motion_scale);
  }
  if (!(std::isfinite(camera_orbit_speed) && std::abs(camera_orbit_speed) <= 10)) {
    return fmt::format("camera_orbit_speed must be in [-10, 10] rad/s (got {})",
                       camera_orbit_speed);
  }
  if (!(std::isfinite(camera_shake_m) && camera_shake_m >= 0 && camera_shake_m <= 0.5)) {
    return fmt::format("camera_shake_m must be in [0, 0.5] (got {})", camera_shake_m);
  }
  if (num_tracks < 0) return fmt::format("num_tracks must not be negative (got {})", num_tracks);
  if (!(object_track_fraction >= 0 && object_track_fraction <= 1)) {
    return fmt::format("object_track_fraction must be in [0, 1] (got {})", object_track_fraction);
  }
  if (flow_points < 0) return fmt::format("flow_points must not be negative (got {})", flow_points);
  return "";
}

std::string SynthOptions::SequenceName() const { return fmt::format("{}_seed{}", preset, seed); }

Intrinsics SynthOptions::CameraIntrinsics() const {
  Intrinsics k;
  k.fx = k.fy = focal_per_width * width;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  k.width = width;
  k.height = height;
  return k;
}

std::vector<std::string> PresetNames() { return {"kubric", "odyssey", "flyingthings"}; }

SynthOptions ParsePreset(const std::string& name) {
  SynthOptions options;
  options.preset = name;
  if (name == "kubric") return options;
  if (name == "odyssey") {
    options.num_frames = 300;
    options.width = 480;
    options.height = 270;
    options.fps = 30;
    options.focal_per_width = 0.6;
    options.min_objects = 4;
    options.max_objects = 10;
    options.num_deformable = 2;
    options.motion_scale = 0.8;
    options.camera_orbit_speed = 0.08;
    options.query_mode = QueryMode::kFirst;
    return options;
  }
  if (name == "flyingthings") {
    options.num_frames = 5;
    options.width = 960;
    options.height = 540;
    options.fps = 10;
    options.focal_per_width = 1050.0 / 960.0;
    options.min_objects = 6;
    options.max_objects = 10;
    options.floating_objects = true;
    options.motion_scale = 1.5;
    options.camera_orbit_speed = 0.3;
    options.camera_shake_m = 0.03;
    return options;
  }
  throw InvalidArgument(
      fmt::format("unknown synth preset '{}' (expected kubric, odyssey or "
                  "flyingthings)",
                  name));
}

SynthOptions OptionsForSpec(const std::string& spec) {
  std::string rest = spec;
  if (rest.rfind("synth:", 0) == 0) rest = rest.substr(6);
  const size_t colon = rest.find(':');
  SynthOptions options = ParsePreset(rest.substr(0, colon));
  if (colon != std::string::npos) {
    const std::string seed_text = rest.substr(colon + 1);
    size_t used = 0;
    unsigned long long seed = 0;
    bool ok = !seed_text.empty() && seed_text[0] != '-';
    if (ok) {
      try {
        seed = std::stoull(seed_text, &used, 10);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    LT3D_CHECK_INPUT(ok && used == seed_text.size(),
                     InvalidArgument,
                     "synth spec '{}': seed '{}' is not a non-negative integer",
                     spec,
                     seed_text);
    options.seed = seed;
  }
  return options;
}

}  // namespace lt3d::synth
