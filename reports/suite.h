// The embedded synthetic benchmark suite: which synthetic videos `lt3d reproduce` evaluates on.
// Train, validation and test scenes use disjoint seed ranges so a model trained on the synthetic
// presets never sees a test scene.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synth/options.h"
#include "synth/seeds.h"

namespace lt3d::reports {

enum class Split { kTrain, kVal, kTest };

// First seed of each split (synth/seeds.h); seeds of a split are base + index.
using synth::kTestSeedBase;
using synth::kTrainSeedBase;
using synth::kValSeedBase;

uint64_t SeedFor(Split split, int index);

struct SuiteOptions {
  int kubric_videos = 20;        // TapVid-Kubric-like test clips (3D Kubric, 2D Kubric tables)
  int odyssey_videos = 2;        // PointOdyssey-like long videos (windows 128 / 512 / full)
  int odyssey_frames = 600;      // frames per long video (>= 512 so every window exists)
  int flyingthings_scenes = 10;  // FlyingThings3D-like scenes, 4 scene-flow pairs each

  // The reduced suite of `reproduce --quick` (a few minutes on 2 cores, for CI).
  static SuiteOptions Quick();
  std::string Validate() const;
};

struct SuiteEntry {
  std::string role;  // "kubric" | "odyssey" | "flyingthings"
  synth::SynthOptions options;
};

// The test-split synthetic videos of the suite, in a fixed order.
std::vector<SuiteEntry> SyntheticTestSuite(const SuiteOptions& options);

}  // namespace lt3d::reports
