// Straightforward implementations of spec/metrics.md, one (i, t) at a time with the spec's own
// wording: Euclidean distances against thresholds, a per-point mask test, survival as explicit
// walks, medians by sorting. No blocking, no squared-distance shortcut, one thread. The fast
// kernels are tested against these on random inputs and benchmarked next to them.
#pragma once

#include "metrics/seed3d.h"
#include "metrics/tapvid.h"
#include "metrics/tapvid3d.h"

namespace lt3d::metrics::reference {

template <typename Real>
Seed3dResult Seed3d(const Seed3dInput<Real>& input, const Seed3dOptions& options);

template <typename Real>
TapvidResult Tapvid2d(const Tapvid2dInput<Real>& input, QueryMode mode);

// Every scaling except kLocalNeighborhood.
template <typename Real>
TapvidResult Tapvid3d(const Tapvid3dInput<Real>& input, const Tapvid3dOptions& options);

}  // namespace lt3d::metrics::reference
