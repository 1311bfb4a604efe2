#include "baselines/oracle2d.h"

#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "baselines/random.h"
#include "core/error.h"
#include "core/parallel.h"

namespace lt3d {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

std::string Oracle2DOptions::Validate() const {
  if (!(sigma_px >= 0)) return fmt::format("oracle sigma_px must be >= 0, got {}", sigma_px);
  if (!(slip_probability >= 0 && slip_probability <= 1)) {
    return fmt::format("oracle slip_probability must be in [0, 1], got {}", slip_probability);
  }
  if (!(slip_px >= 0)) return fmt::format("oracle slip_px must be >= 0, got {}", slip_px);
  if (slip_frames < 1) return fmt::format("oracle slip_frames must be >= 1, got {}", slip_frames);
  return "";
}

Oracle2DTracker::Oracle2DTracker(TrackSet gt, Oracle2DOptions options)
    : gt_(std::move(gt)), options_(std::move(options)) {
  std::string why = options_.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "{}", why);
  why = gt_.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "oracle2d GT tracks: {}", why);
}

TrackSet Oracle2DTracker::Track(const Sequence& seq, const TrackSet& queries) const {
  const int num_frames = seq.NumFrames();
  CheckQueries(queries, num_frames, "oracle2d on " + seq.name);
  LT3D_CHECK_INPUT(
      queries.num_tracks == gt_.num_tracks && num_frames == gt_.num_frames,
      InvalidArgument,
      "oracle2d on {}: {} queries over {} frames, but the GT has {} tracks over {} frames",
      seq.name,
      queries.num_tracks,
      num_frames,
      gt_.num_tracks,
      gt_.num_frames);
  TrackSet out = InitTracks2D(queries, num_frames);
  const Oracle2DOptions& o = options_;
  ParallelFor(0, out.num_tracks, [&](std::ptrdiff_t i_long) {
    const int i = static_cast<int>(i_long);
    const int t_query = out.query_frame[i];
    if (t_query < 0) return;
    SplitMix64 rng = SplitMix64::Keyed({o.seed, static_cast<uint64_t>(i)});
    int slip_left = 0;
    float slip_u = 0, slip_v = 0;
    for (int t = 0; t < num_frames; ++t) {
      const size_t k = out.Index(i, t);
      // Every frame draws the same numbers whatever happens, so the jitter of one frame does
      // not depend on whether a slip started before it.
      const auto [nu, nv] = rng.Normal2();
      const double start_draw = rng.Uniform();
      const double angle = 2.0 * kPi * rng.Uniform();
      out.occluded[k] = gt_.occluded[k];
      if (t == t_query) {
        slip_left = 0;
        out.occluded[k] = 0;
        continue;
      }
      if (slip_left == 0 && start_draw < o.slip_probability) {
        slip_left = o.slip_frames;
        slip_u = static_cast<float>(o.slip_px * std::cos(angle));
        slip_v = static_cast<float>(o.slip_px * std::sin(angle));
      }
      float du = static_cast<float>(o.sigma_px * nu), dv = static_cast<float>(o.sigma_px * nv);
      if (slip_left > 0) {
        du += slip_u;
        dv += slip_v;
        --slip_left;
      }
      out.uv[2 * k] = gt_.uv[2 * k] + du;
      out.uv[2 * k + 1] = gt_.uv[2 * k + 1] + dv;
    }
  });
  return out;
}

}  // namespace lt3d
