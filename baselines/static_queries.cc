#include "baselines/static_queries.h"

#include <limits>

#include "core/error.h"
#include "lifting/projection.h"

namespace lt3d {

TrackSet HoldQueriesStill(const TrackSet& queries, const std::vector<Camera>& cameras) {
  LT3D_CHECK_INPUT(static_cast<int>(cameras.size()) == queries.num_frames,
                   InvalidArgument,
                   "static: {} cameras for {} frames",
                   cameras.size(),
                   queries.num_frames);
  TrackSet out(queries.num_tracks, queries.num_frames);  // every point visible and valid
  out.query_frame = queries.query_frame;
  out.query_xyz = queries.query_xyz;
  out.query_uv = queries.query_uv;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < out.num_tracks; ++i) {
    const bool queried = queries.query_frame[i] >= 0;
    for (int t = 0; t < out.num_frames; ++t) {
      for (int k = 0; k < 3; ++k)
        out.xyz[3 * out.Index(i, t) + k] = queried ? queries.query_xyz[3 * i + k] : nan;
    }
  }
  out.uv = ProjectTracks(out, cameras).uv;
  return out;
}

}  // namespace lt3d
