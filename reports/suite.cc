#include "reports/suite.h"

#include <fmt/format.h>

namespace lt3d::reports {

uint64_t SeedFor(Split split, int index) {
  const uint64_t base = split == Split::kTrain ? kTrainSeedBase
                        : split == Split::kVal ? kValSeedBase
                                               : kTestSeedBase;
  return base + static_cast<uint64_t>(index);
}

SuiteOptions SuiteOptions::Quick() {
  SuiteOptions quick;
  quick.kubric_videos = 3;
  quick.odyssey_videos = 1;
  quick.odyssey_frames = 128;
  quick.flyingthings_scenes = 2;
  return quick;
}

std::string SuiteOptions::Validate() const {
  if (kubric_videos < 0 || odyssey_videos < 0 || flyingthings_scenes < 0) return "video counts must be >= 0";
  if (odyssey_videos > 0 && odyssey_frames < 2) return "odyssey videos need at least 2 frames";
  return "";
}

std::vector<SuiteEntry> SyntheticTestSuite(const SuiteOptions& options) {
  std::vector<SuiteEntry> entries;
  for (int i = 0; i < options.kubric_videos; ++i) {
    synth::SynthOptions o = synth::ParsePreset("kubric");
    o.seed = SeedFor(Split::kTest, i);
    entries.push_back({"kubric", o});
  }
  for (int i = 0; i < options.odyssey_videos; ++i) {
    synth::SynthOptions o = synth::ParsePreset("odyssey");
    o.seed = SeedFor(Split::kTest, i);
    o.num_frames = options.odyssey_frames;
    entries.push_back({"odyssey", o});
  }
  for (int i = 0; i < options.flyingthings_scenes; ++i) {
    synth::SynthOptions o = synth::ParsePreset("flyingthings");
    o.seed = SeedFor(Split::kTest, i);
    entries.push_back({"flyingthings", o});
  }
  return entries;
}

}  // namespace lt3d::reports
