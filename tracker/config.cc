#include "tracker/config.h"

#include <cmath>
#include <fstream>
#include <set>

#include "core/error.h"

namespace lt3d::tracker {

#define LT3D_TRACKER_FIELDS(X)                                                                  \
  X(name) X(num_points) X(voxel_base) X(channels) X(k) X(weight_mid) X(pcf_heads) X(query_dim) \
  X(cost_dim) X(motion_history) X(fusion_layers) X(fusion_heads) X(memory_offsets)              \
  X(selective_decoding) X(multi_appearance) X(use_motion_prior) X(static_gate) X(gate_threshold_m) X(w_gate) X(refine_iterations) X(train_width) X(train_height) \
  X(clip_frames) X(batch) X(train_queries) X(sceneflow_points) X(sceneflow_moving_fraction) X(moving_threshold_m) X(samples_per_scene) X(lr)       \
  X(weight_decay) X(lr_decay_steps) X(lr_decay) X(sceneflow_steps) X(track_steps)               \
  X(w_sceneflow) X(w_track) X(w_smooth) X(w_rigid) X(w_iso) X(w_occlusion) X(level_gamma)       \
  X(rigid_neighbours) X(aug_flip) X(aug_scale_min) X(aug_scale_max) X(aug_temporal_flip)

double TrackerConfig::Voxel(int level) const { return voxel_base * std::pow(2.0, level - 1); }

void TrackerConfig::Validate() const {
  auto require = [](bool ok, const char* field, const char* expected) {
    LT3D_CHECK_INPUT(ok, InvalidArgument, "tracker config: field '{}' must be {}", field, expected);
  };
  require(num_points >= 16, "num_points", ">= 16");
  require(voxel_base > 0 && std::isfinite(voxel_base), "voxel_base", "a positive number");
  require(channels.size() >= 2 && channels.size() <= 6, "channels", "2 to 6 levels");
  for (int c : channels) require(c >= 4 && c % 4 == 0, "channels", "multiples of 4");
  for (int c : channels) require((c / 4) % pcf_heads == 0, "pcf_heads", "a divisor of every channels[l] / 4");
  require(k >= 1 && k <= 64, "k", "in [1, 64]");
  require(weight_mid >= 1, "weight_mid", ">= 1");
  require(pcf_heads >= 1, "pcf_heads", ">= 1");
  require(query_dim >= 8 && query_dim % fusion_heads == 0, "query_dim",
          ">= 8 and a multiple of fusion_heads");
  require(query_dim % 4 == 0, "query_dim", "a multiple of 4 (GroupNorm groups)");
  require(cost_dim >= 4, "cost_dim", ">= 4");
  require(motion_history >= 1, "motion_history", ">= 1");
  require(fusion_layers >= 1, "fusion_layers", ">= 1");
  require(fusion_heads >= 1, "fusion_heads", ">= 1");
  for (int o : memory_offsets) require(o >= 1, "memory_offsets", "positive frame offsets");
  require(train_width >= 16 && train_height >= 16, "train_width/train_height", ">= 16");
  require(clip_frames >= 2, "clip_frames", ">= 2");
  require(batch >= 1, "batch", ">= 1");
  require(train_queries >= 1, "train_queries", ">= 1");
  require(sceneflow_points >= 1, "sceneflow_points", ">= 1");
  require(sceneflow_moving_fraction >= 0 && sceneflow_moving_fraction <= 1, "sceneflow_moving_fraction", "in [0, 1]");
  require(moving_threshold_m >= 0, "moving_threshold_m", ">= 0");
  require(samples_per_scene >= 1, "samples_per_scene", ">= 1");
  require(lr > 0, "lr", "> 0");
  require(weight_decay >= 0, "weight_decay", ">= 0");
  require(lr_decay_steps >= 1, "lr_decay_steps", ">= 1");
  require(lr_decay > 0 && lr_decay <= 1, "lr_decay", "in (0, 1]");
  require(sceneflow_steps >= 0 && track_steps >= 0, "sceneflow_steps/track_steps", ">= 0");
  require(w_sceneflow >= 0 && w_track >= 0 && w_smooth >= 0 && w_rigid >= 0 && w_iso >= 0 &&
              w_occlusion >= 0,
          "w_*", ">= 0");
  require(refine_iterations >= 1 && refine_iterations <= 8, "refine_iterations", "in [1, 8]");
  require(gate_threshold_m > 0 && std::isfinite(gate_threshold_m), "gate_threshold_m", "a positive number");
  require(w_gate >= 0, "w_gate", ">= 0");
  require(level_gamma > 0, "level_gamma", "> 0");
  require(rigid_neighbours >= 1, "rigid_neighbours", ">= 1");
  require(aug_scale_min > 0 && aug_scale_min <= aug_scale_max, "aug_scale_min/aug_scale_max",
          "0 < min <= max");
}

nlohmann::json TrackerConfig::ToJson() const {
  nlohmann::json json;
#define LT3D_TO_JSON(f) json[#f] = f;
  LT3D_TRACKER_FIELDS(LT3D_TO_JSON)
#undef LT3D_TO_JSON
  return json;
}

TrackerConfig TrackerConfig::FromJson(const nlohmann::json& json) {
  LT3D_CHECK_INPUT(json.is_object(), FormatError, "tracker config: expected a JSON object");
  TrackerConfig config;
  std::set<std::string> known;
#define LT3D_FROM_JSON(f)                                                                      \
  known.insert(#f);                                                                            \
  if (json.contains(#f)) {                                                                     \
    try {                                                                                      \
      json.at(#f).get_to(config.f);                                                            \
    } catch (const nlohmann::json::exception&) {                                               \
      throw FormatError(fmt::format("tracker config: field '{}' has the wrong type", #f));     \
    }                                                                                          \
  }
  LT3D_TRACKER_FIELDS(LT3D_FROM_JSON)
#undef LT3D_FROM_JSON
  for (const auto& item : json.items()) {
    LT3D_CHECK_INPUT(known.count(item.key()), FormatError, "tracker config: unknown field '{}'",
                     item.key());
  }
  config.Validate();
  return config;
}

TrackerConfig TrackerConfig::Preset(const std::string& name) {
  TrackerConfig config;
  if (name == "cpu") return config;
  if (name == "paper") {
    config.name = "paper";
    config.num_points = 60000;
    config.voxel_base = 0.025;
    config.channels = {64, 96, 192, 384, 512};
    config.query_dim = 128;
    config.cost_dim = 128;
    config.clip_frames = 16;
    config.batch = 8;
    config.train_queries = 256;
    config.sceneflow_points = 8192;
    config.samples_per_scene = 1;
    config.lr_decay_steps = 20000;
    config.sceneflow_steps = 200000;
    config.track_steps = 100000;
    return config;
  }
  throw InvalidArgument(fmt::format("tracker config: unknown preset '{}' (cpu, paper)", name));
}

TrackerConfig TrackerConfig::Load(const std::string& preset_or_file) {
  if (preset_or_file == "cpu" || preset_or_file == "paper") return Preset(preset_or_file);
  std::ifstream in(preset_or_file);
  LT3D_CHECK_INPUT(in.good(), IoError, "tracker config {}: cannot open the file", preset_or_file);
  nlohmann::json json;
  try {
    in >> json;
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(fmt::format("tracker config {}: not valid JSON ({})", preset_or_file, e.what()));
  }
  try {
    return FromJson(json);
  } catch (const Error& e) {
    throw FormatError(fmt::format("{}: {}", preset_or_file, e.what()));
  }
}

}  // namespace lt3d::tracker
