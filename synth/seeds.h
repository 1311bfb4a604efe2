// The seed ranges of the synthetic generator's splits. Train, validation and test scenes use
// disjoint ranges, so a model trained on the synthetic presets (tracker/) never sees a scene of
// the benchmark suite (reports/suite.h); a split's seeds are its base + index.
#pragma once

#include <cstdint>

namespace lt3d::synth {

inline constexpr uint64_t kTrainSeedBase = 0;
inline constexpr uint64_t kValSeedBase = 1'000'000;
inline constexpr uint64_t kTestSeedBase = 2'000'000;

}  // namespace lt3d::synth
