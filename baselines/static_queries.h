// "static", queries held still: every query held at its query point (world frame) in every frame
// and predicted visible. The floor of any tracker in the world frame: exact on the points that do
// not move (within 1 cm of the query point, metrics/seed3d.h), wrong on every moving one. Frames,
// depth and cameras are not read; uv is the query point projected into each frame's camera (NaN
// behind it), so the 2D metrics score the same held-still prediction.
#pragma once

#include <vector>

#include "core/geometry.h"
#include "core/tracks.h"

namespace lt3d {

// `queries` carries query_frame and query_xyz per track (a sequence's GT); tracks never queried
// (query frame < 0) are NaN in every frame. `cameras`: one per frame, as the sequence's;
// InvalidArgument when their count is not the frame count.
TrackSet HoldQueriesStill(const TrackSet& queries, const std::vector<Camera>& cameras);

}  // namespace lt3d
