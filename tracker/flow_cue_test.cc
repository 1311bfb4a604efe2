// Tests of tracker::FlowCue (tracker/flow_cue.h): from GT positions at frame t, its proposals for
// frame t + 1 follow the moving points, leave the static ones where they are (most of them found
// still), it proposes nothing for points occluded at t, the surface around a point moves it
// where its own pixel has no depth, a drifted static query is found again at its query point, and
// the rigid motion fitted to the surface around a moving point errs less than its own pixel's flow.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "synth/options.h"
#include "synth/synth.h"
#include "tracker/flow_cue.h"

namespace lt3d::tracker {
namespace {

double Median(std::vector<double> v) {
  REQUIRE(!v.empty());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A kubric-like video of the default 256 x 256 size (DIS needs the texture a small image lacks).
Sequence Video(uint64_t seed, int frames, int tracks) {
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.seed = seed;
  options.num_frames = frames;
  options.num_tracks = tracks;
  return synth::GenerateSequence(options);
}

bool Proposed(CueKind kind) { return kind == CueKind::kFlow || kind == CueKind::kNeighbours || kind == CueKind::kStill; }

struct CueCounts {
  std::vector<double> moving_error, moving_shift, static_error;
  long moving = 0, moving_proposed = 0, occluded = 0, occluded_own = 0, occluded_unseen = 0;
  long moving_still = 0, moving_unseen = 0, static_points = 0, static_still = 0;
  long hiding = 0, hiding_unseen = 0, hiding_flow = 0;  // static points visible at t, occluded at t + 1
  std::map<CueKind, long> moving_kinds;
};

// Every GT point of every frame pair of `seq`, proposed from its GT position at t.
CueCounts Measure(const Sequence& seq, FlowCue& cue) {
  const TrackSet& gt = *seq.gt;
  CueCounts c;
  for (int t = 0; t + 1 < seq.NumFrames(); ++t) {
    std::vector<float> xyz, out;
    std::vector<int> track;
    for (int i = 0; i < gt.num_tracks; ++i) {
      if (!gt.valid[gt.Index(i, t)] || !gt.valid[gt.Index(i, t + 1)]) continue;
      track.push_back(i);
      for (int k = 0; k < 3; ++k) xyz.push_back(gt.Xyz(i, t)[k]);
    }
    out.assign(xyz.size(), 0.f);
    std::vector<CueKind> kind(track.size());
    cue.Propose(t, t + 1, xyz.data(), static_cast<int64_t>(track.size()), out.data(), kind.data());
    for (size_t r = 0; r < track.size(); ++r) {
      const int i = track[r];
      const bool is_proposed = Proposed(kind[r]);
      if (gt.Occluded(i, t)) {
        ++c.occluded;
        c.occluded_own += kind[r] == CueKind::kFlow || kind[r] == CueKind::kStill;
        c.occluded_unseen += kind[r] == CueKind::kUnseen;
        continue;
      }
      const double shift = (gt.Xyz(i, t + 1) - gt.Xyz(i, t)).cast<double>().norm();
      if (gt.Occluded(i, t + 1)) {
        if (shift < 0.001) {
          ++c.hiding;
          c.hiding_unseen += kind[r] == CueKind::kUnseen;
          c.hiding_flow += kind[r] == CueKind::kFlow;
        }
        continue;
      }
      const bool moving = shift > 0.02;
      if (moving) {
        ++c.moving;
        c.moving_proposed += is_proposed;
        c.moving_still += kind[r] == CueKind::kStill;
        c.moving_unseen += kind[r] == CueKind::kUnseen;
        ++c.moving_kinds[kind[r]];
      } else if (shift < 0.001) {
        ++c.static_points;
        c.static_still += kind[r] == CueKind::kStill;
      }
      if (!is_proposed) continue;
      const Eigen::Vector3f proposed(out[3 * r], out[3 * r + 1], out[3 * r + 2]);
      const double error = (proposed - gt.Xyz(i, t + 1)).cast<double>().norm();
      if (moving) {
        c.moving_error.push_back(error);
        c.moving_shift.push_back(shift);
      } else if (shift < 0.001) {
        c.static_error.push_back(error);
      }
    }
  }
  return c;
}

}  // namespace

TEST_CASE("flow_cue_follows_moving_points_and_proposes_nothing_for_occluded_ones", "[tracker]") {
  const Sequence seq = Video(4242, 8, 512);
  FlowCue cue(seq);
  const CueCounts c = Measure(seq, cue);
  const double moving_error = Median(c.moving_error), moving_shift = Median(c.moving_shift);
  const double static_error = Median(c.static_error);
  INFO("moving: " << c.moving_proposed << " of " << c.moving << " proposed (" << c.moving_still
                  << " found still), median error " << moving_error << " m against a median shift of " << moving_shift
                  << " m; static: " << c.static_still << " of " << c.static_points << " found still, median error "
                  << static_error << " m; occluded: " << c.occluded_own << " of " << c.occluded << " by their own flow, "
                  << c.occluded_unseen << " unseen");
  CHECK(c.moving > 200);
  CHECK(c.occluded > 100);
  // Held still, a moving point's error is its shift, and moved half-way half of it: the cue must
  // recover most of it (measured: 0.0068 m against a median shift of 0.160 m with the eighteenth
  // session's flow, without DIS's variational refinement; 0.0088 m with it and the rigid fit of
  // 11.; before 11. 0.033 m against 0.149 m, and 0.026 against 0.128 without the surface around
  // the points that fail their own check).
  CHECK(moving_error < 0.4 * moving_shift);
  CHECK(c.moving_proposed > 0.5 * c.moving);
  // A static point stays within millimetres (measured: a median of 0, most being found still, and
  // 2.7 mm with that part off); a flow that slid onto a neighbouring surface would put it
  // centimetres off.
  CHECK(static_error < 0.008);
  // The images find most static points still (their flow lands within half a pixel of where the
  // camera of t + 1 sees them, or within 1.5 px where the depth map there still shows their
  // surface, the fit of 11. agreeing: measured 1383 of 1475; 1435 with DIS's variational
  // refinement; before 11., 1449, and 1415 with the half pixel alone), and few moving ones
  // (measured 65 of 1621; 78 with the refinement; before 11. 95, and 26 with the half pixel alone:
  // the cost of 8.); a cue that called every point still, or none, fails one of the two.
  CHECK(c.static_still > 0.5 * c.static_points);
  CHECK(c.moving_still < 0.1 * c.moving);
  // A point occluded at t is not the surface its pixel shows: no proposal from its own flow, up to
  // occluders within the 3% depth tolerance (measured 13 of 339; 11 with DIS's variational
  // refinement, 16 before 11.; without the depth check, every one). Most are unseen, the surface
  // nearer than the point (measured 252; the
  // tracker holds them); the rest, where the depth map has nothing or lies behind the point, may
  // take the surface around them.
  CHECK(c.occluded_own < 0.1 * c.occluded);
  CHECK(c.occluded_unseen > 0.6 * c.occluded);
  CHECK(cue.FlowsComputed() == 2 * (seq.NumFrames() - 1));
  // With its parts off (FlowCueOptions), nothing is found still or moved by its neighbours.
  FlowCueOptions bare;
  bare.static_snap_px = 0;
  bare.neighbour_radius_m = 0;
  bare.seen_still_px = 0;
  bare.hidden_still_px = 0;
  FlowCue plain(seq, bare);
  const CueCounts b = Measure(seq, plain);
  CHECK(b.static_still == 0);
  CHECK(b.moving_kinds.count(CueKind::kNeighbours) == 0);
  CHECK(Median(b.static_error) < 0.008);
}

TEST_CASE("flow_cue_holds_static_points_its_flow_errs_on_and_those_about_to_be_hidden", "[tracker]") {
  const Sequence seq = Video(4246, 12, 1024);
  FlowCue with_parts(seq);
  FlowCueOptions off;  // 8. and 9. off: the twelfth session's cue
  off.seen_still_px = 0;
  off.hidden_still_px = 0;
  FlowCue without(seq, off);
  const CueCounts c = Measure(seq, with_parts);
  const CueCounts b = Measure(seq, without);
  INFO("static found still: " << c.static_still << " of " << c.static_points << " (without 8. and 9.: " << b.static_still
                              << "); moving found still " << c.moving_still << " (" << b.moving_still << "), unseen "
                              << c.moving_unseen << " (" << b.moving_unseen << ") of " << c.moving
                              << "; static points hidden at t + 1: " << c.hiding << ", unseen " << c.hiding_unseen << " ("
                              << b.hiding_unseen << "), moved by their flow " << c.hiding_flow << " (" << b.hiding_flow << ")");
  REQUIRE(b.hiding_flow >= 8);  // the scene holds such points (measured 10; 13 with DIS's refinement)
  // 8.: a static point whose flow misses the half-pixel test by under 1.5 px, where the depth map
  // still shows its surface, is found still (measured 3733 of 4113 static points, 3482 without 8.
  // and 9.: without DIS's variational refinement the flow of a static surface errs more, which 8.
  // catches; with it 3989 and 3953, and before the fit of 11., 4010 and 3895); a moving point
  // rarely (67 of 4725, 4 without 8. and 9.; with the refinement 78 and 4; before 11., 100 and
  // 24).
  CHECK(c.static_still > b.static_still);
  CHECK(c.moving_still < 0.05 * c.moving);
  // 9.: a static point that a nearer surface hides at t + 1 is unseen, not moved by the flow that
  // surface dragged (measured: of 47 such points, 2 moved by their flow and 8 unseen, against 10
  // and 0 without 9.; with DIS's variational refinement 3 and 11 against 13 and 0; before 11., 4
  // and 19 against 23 and 0; the others are found still or get no proposal).
  CHECK(b.hiding_unseen == 0);
  CHECK(c.hiding_flow < 0.5 * b.hiding_flow);
  CHECK(c.hiding_unseen > c.hiding_flow);
  // A moving point rarely (measured 4 of 4725; 6 with the refinement): those on the surface that
  // comes nearer land on it
  // and keep their flow.
  CHECK(c.moving_unseen < 0.05 * c.moving);
  CHECK(Median(c.static_error) <= Median(b.static_error));
}

TEST_CASE("flow_cue_moves_a_point_without_depth_by_the_surface_around_it", "[tracker]") {
  const Sequence seq = Video(4245, 4, 512);
  const TrackSet& gt = *seq.gt;
  // The same video with a 3 x 3 hole in frame t's depth map at every moving point visible at t
  // and t + 1: their own pixel now has no depth, the surface around them has.
  std::vector<FrameData> frames;
  for (int t = 0; t < seq.NumFrames(); ++t) frames.push_back(seq.Frame(t));
  std::vector<std::pair<int, int>> holes;  // (frame, track)
  for (int t = 0; t + 1 < seq.NumFrames(); ++t) {
    frames[t].depth = frames[t].depth.clone();
    for (int i = 0; i < gt.num_tracks; ++i) {
      if (!gt.valid[gt.Index(i, t)] || !gt.valid[gt.Index(i, t + 1)] || gt.Occluded(i, t) || gt.Occluded(i, t + 1)) continue;
      if ((gt.Xyz(i, t + 1) - gt.Xyz(i, t)).norm() < 0.02) continue;
      const Eigen::Vector2d uv = seq.cameras[t].intrinsics.Project(seq.cameras[t].cam_from_world * gt.Xyz(i, t).cast<double>());
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 1 || v < 1 || u + 1 >= seq.width || v + 1 >= seq.height) continue;
      frames[t].depth(cv::Rect(u - 1, v - 1, 3, 3)).setTo(std::numeric_limits<float>::quiet_NaN());
      holes.emplace_back(t, i);
    }
  }
  Sequence holed = seq;
  holed.frames = std::make_shared<InMemoryFrames>(std::move(frames));
  auto measure = [&](FlowCueOptions options, long* neighbours) {
    FlowCue cue(holed, options);
    std::vector<double> error, shift;
    *neighbours = 0;
    for (const auto& [t, i] : holes) {
      const Eigen::Vector3f x = gt.Xyz(i, t);
      float out[3] = {0, 0, 0};
      CueKind kind = CueKind::kNone;
      cue.Propose(t, t + 1, x.data(), 1, out, &kind);
      if (kind != CueKind::kNeighbours) continue;
      ++*neighbours;
      error.push_back((Eigen::Vector3f(out[0], out[1], out[2]) - gt.Xyz(i, t + 1)).cast<double>().norm());
      shift.push_back((gt.Xyz(i, t + 1) - x).cast<double>().norm());
    }
    return std::make_pair(error, shift);
  };
  long neighbours = 0;
  const auto [error, shift] = measure({}, &neighbours);
  INFO(neighbours << " of " << holes.size() << " holed moving points moved by their neighbours, median error "
                  << Median(error) << " m against a median shift of " << Median(shift) << " m");
  REQUIRE(holes.size() > 100);
  CHECK(neighbours > 0.5 * static_cast<double>(holes.size()));
  // Held still the error would be the shift; the surface around a point moves with it (one
  // object), so its motion recovers most of the shift, as the point's own flow does (measured: a
  // median error of 0.0090 m against a median shift of 0.097 m, 726 of the 733 points moved,
  // without DIS's variational refinement; with it 0.011 m and 732 with the rigid fit of 11. in
  // place of the median motion, 0.027 m and 728 with the median).
  CHECK(Median(error) < 0.4 * Median(shift));
  // Without the neighbours the holed points get no proposal.
  FlowCueOptions bare;
  bare.neighbour_radius_m = 0;
  long none = 0;
  measure(bare, &none);
  CHECK(none == 0);
}

TEST_CASE("flow_cue_store_shares_flows_with_the_bits_of_computing_them_again", "[tracker]") {
  const Sequence seq = Video(4244, 4, 64);
  const TrackSet& gt = *seq.gt;
  auto propose = [&](FlowCue& cue, int from, int to) {
    std::vector<float> xyz, out(3 * gt.num_tracks, 0.f);
    for (int i = 0; i < gt.num_tracks; ++i) {
      for (int k = 0; k < 3; ++k) xyz.push_back(gt.Xyz(i, from)[k]);
    }
    std::vector<CueKind> kind(gt.num_tracks);
    cue.Propose(from, to, xyz.data(), gt.num_tracks, out.data(), kind.data());
    return std::make_pair(out, kind);
  };
  FlowStore store;
  FlowCue first(seq, {}, &store), again(seq, {}, &store), alone(seq);
  const auto a = propose(first, 0, 1), b = propose(first, 2, 1);
  CHECK(first.FlowsComputed() == 4);
  CHECK(store.flows.size() == 4);
  // A second cue on the store computes nothing and proposes the same bits as one without it.
  CHECK(propose(again, 0, 1) == a);
  CHECK(propose(again, 2, 1) == b);
  CHECK(again.FlowsComputed() == 0);
  CHECK(propose(alone, 0, 1) == a);
  CHECK(propose(alone, 2, 1) == b);
  CHECK(alone.FlowsComputed() == 4);
  CHECK(std::count_if(a.second.begin(), a.second.end(), Proposed) > 0);
  // Past the budget nothing more is kept, and flows are computed anew.
  FlowStore small;
  small.max_bytes = 1;
  FlowCue tight(seq, {}, &small);
  CHECK(propose(tight, 0, 1) == a);
  CHECK(small.flows.empty());
}

TEST_CASE("flow_cue_refinds_a_drifted_static_query_where_it_is_seen_and_no_moving_one", "[tracker]") {
  const Sequence seq = Video(4247, 12, 512);
  const TrackSet& gt = *seq.gt;
  // Queries: the tracks seen at frame 0, their first appearances read there.
  std::vector<int> track;
  std::vector<float> query;
  for (int i = 0; i < gt.num_tracks; ++i) {
    if (!gt.valid[gt.Index(i, 0)] || gt.Occluded(i, 0)) continue;
    track.push_back(i);
    for (int k = 0; k < 3; ++k) query.push_back(gt.Xyz(i, 0)[k]);
  }
  const auto n = static_cast<int64_t>(track.size());
  struct Counts {
    long static_seen = 0, static_refound = 0, static_hidden = 0, hidden_refound = 0, moving = 0, moving_refound = 0;
    long at_query_refound = 0, with_appearance = 0;
  };
  auto measure = [&](const FlowCueOptions& options) {
    FlowCue cue(seq, options);
    const std::vector<float> first = cue.Appearances(0, query.data(), n);
    Counts c;
    for (int64_t r = 0; r < n; ++r) {
      c.with_appearance += std::any_of(first.begin() + r * cue.PatchSize(), first.begin() + (r + 1) * cue.PatchSize(),
                                       [](float a) { return a != 0.f; });
    }
    for (int t = 1; t < seq.NumFrames(); ++t) {
      // Static queries 15 cm off their query point (a chain that drifted), moving ones at their GT
      // position (tracked right), each once at its query point too.
      std::vector<float> xyz(3 * n);
      std::vector<int> role(n, 0);  // 1 static seen, 2 static hidden, 3 moving seen
      for (int64_t r = 0; r < n; ++r) {
        const int i = track[r];
        const double shift = (gt.Xyz(i, t) - gt.Xyz(i, 0)).cast<double>().norm();
        const bool seen = gt.valid[gt.Index(i, t)] && !gt.Occluded(i, t);
        for (int k = 0; k < 3; ++k) xyz[3 * r + k] = gt.Xyz(i, t)[k];
        if (shift < 0.001) {
          xyz[3 * r] += 0.15f;
          role[r] = seen ? 1 : 2;
        } else if (shift > 0.05 && seen) {
          role[r] = 3;
        }
      }
      std::vector<uint8_t> refound(n), at_query(n);
      cue.Refind(t, query.data(), xyz.data(), first.data(), n, refound.data());
      cue.Refind(t, query.data(), query.data(), first.data(), n, at_query.data());
      for (int64_t r = 0; r < n; ++r) {
        c.at_query_refound += at_query[r];
        if (role[r] == 1) ++c.static_seen, c.static_refound += refound[r];
        if (role[r] == 2) ++c.static_hidden, c.hidden_refound += refound[r];
        if (role[r] == 3) ++c.moving, c.moving_refound += refound[r];
      }
    }
    return c;
  };
  const Counts c = measure({});
  INFO("of " << n << " queries " << c.with_appearance << " have a first appearance; re-found: static seen "
             << c.static_refound << " of " << c.static_seen << ", static hidden " << c.hidden_refound << " of "
             << c.static_hidden << ", moving (tracked right) " << c.moving_refound << " of " << c.moving);
  REQUIRE(c.with_appearance > n / 2);
  REQUIRE(c.static_seen > 1000);
  REQUIRE(c.moving > 1000);
  // A static query the chain moved off its point is found again where the camera sees it
  // (measured: 900 of 2105; 49 at 2 cm off, 1337 at 60 cm: the patch where it went must match its
  // first appearance worse by the 0.1 margin, which a smooth texture a few pixels off does not);
  // one that never moved is left alone.
  CHECK(c.static_refound > 0.3 * c.static_seen);
  CHECK(c.at_query_refound == 0);
  // A moving query tracked right stays where it is (measured 3 of 2052): its query point shows
  // another surface, or the same one shifted, which matches its first appearance worse than where
  // it went. Pulling every query back, or none, fails one of these.
  CHECK(c.moving_refound < 0.05 * c.moving);
  // A static query hidden at t is not re-found through what hides it (measured 0 of 139).
  REQUIRE(c.static_hidden > 50);
  CHECK(c.hidden_refound < 0.1 * c.static_hidden);
  // Off (refind_min_ncc 0), nothing is re-found.
  FlowCueOptions off;
  off.refind_min_ncc = 0;
  const Counts o = measure(off);
  CHECK(o.static_refound == 0);
  CHECK(o.moving_refound == 0);
}

TEST_CASE("move_confirmer_holds_a_long_still_track_until_a_second_step_confirms_its_move", "[tracker]") {
  const float at[3] = {1.f, 2.f, 3.f}, first[3] = {1.1f, 2.f, 3.f}, second[3] = {1.2f, 2.f, 3.f};
  MoveConfirmer confirm(2, 3);
  // Held fewer than 3 steps: a proposal moves the track at once.
  confirm.Moved(0, false);
  confirm.Moved(0, false);
  CHECK(confirm.Take(0, first));
  CHECK_FALSE(confirm.Pending(0));
  // Held 3 steps: the first proposal waits; the cue then proposes from it.
  for (int step = 0; step < 3; ++step) confirm.Moved(1, false);
  CHECK_FALSE(confirm.Take(1, first));
  CHECK(confirm.Pending(1));
  CHECK(std::equal(first, first + 3, confirm.From(1, at)));
  CHECK(confirm.From(0, at) == at);
  confirm.Moved(1, false);
  // The next step's proposal is taken: the track moves (both steps at once), nothing pending.
  CHECK(confirm.Take(1, second));
  CHECK_FALSE(confirm.Pending(1));
  CHECK(confirm.From(1, at) == at);
  confirm.Moved(1, true);
  // Having moved, its next proposal moves it at once.
  CHECK(confirm.Take(1, first));
  // A pending move the next step does not take (held still, unseen, no proposal, the gate's hold)
  // is dropped, and the track waits again on its next proposal.
  for (int step = 0; step < 3; ++step) confirm.Moved(0, false);
  CHECK_FALSE(confirm.Take(0, first));
  confirm.Drop(0);
  CHECK_FALSE(confirm.Pending(0));
  CHECK(confirm.From(0, at) == at);
  confirm.Moved(0, false);
  CHECK_FALSE(confirm.Take(0, second));
  // Off (after 0): every proposal moves its track.
  MoveConfirmer off(1, 0);
  for (int step = 0; step < 100; ++step) off.Moved(0, false);
  CHECK(off.Take(0, first));
  CHECK_THROWS_AS(MoveConfirmer(1, -1), InvalidArgument);
}

TEST_CASE("flow_cue_rigid_fit_errs_less_on_moving_points_and_holds_static_ones", "[tracker]") {
  const Sequence seq = Video(4242, 8, 512);
  // 11.: the surface's fitted motion against each point's own flow, from GT positions at t.
  FlowCue fitted(seq);
  FlowCueOptions own;
  own.rigid_radius_m = 0;
  FlowCue plain(seq, own);
  const CueCounts c = Measure(seq, fitted);
  const CueCounts b = Measure(seq, plain);
  const double fitted_error = Median(c.moving_error), own_error = Median(b.moving_error);
  INFO("moving: median error " << fitted_error << " m fitted, " << own_error << " m by their own flow (median shift "
                               << Median(c.moving_shift) << " m), found still " << c.moving_still << " and "
                               << b.moving_still << " of " << c.moving << "; static: median error "
                               << Median(c.static_error) << " and " << Median(b.static_error) << " m, found still "
                               << c.static_still << " and " << b.static_still << " of " << c.static_points);
  REQUIRE(c.moving > 200);
  // Measured: 0.0068 m against 0.0113 m, for a median shift of 0.160 m (0.0088 against 0.0107 with
  // DIS's variational refinement, before the eighteenth session). A fit that took the wrong
  // surface's motion (the floor under a moving object, or the mean of both) would err by a share
  // of the shift; one no better than the point's own pixel would not pass.
  CHECK(fitted_error < 0.9 * own_error);
  // x is found still only where the fit agrees: no more moving points (measured 65 against 69 of
  // 1621; 78 against 84 with the variational refinement), the static ones held within millimetres
  // as before (median error 0; 1383 of 1475 found still).
  CHECK(c.moving_still <= b.moving_still);
  CHECK(Median(c.static_error) < 0.008);
  CHECK(c.static_still > 0.5 * c.static_points);
}

TEST_CASE("flow_cue_proposes_nothing_outside_the_image_or_behind_the_camera", "[tracker]") {
  const Sequence seq = Video(4243, 2, 8);
  FlowCue cue(seq);
  const Camera& cam = seq.cameras[0];
  const Rigid3 world_from_cam = cam.cam_from_world.Inverse();
  // Far to the left of the image, and behind the camera.
  const Eigen::Vector3d outside = world_from_cam * Eigen::Vector3d(-50, 0, 2);
  const Eigen::Vector3d behind = world_from_cam * Eigen::Vector3d(0, 0, -2);
  std::vector<float> xyz = {static_cast<float>(outside.x()), static_cast<float>(outside.y()), static_cast<float>(outside.z()),
                            static_cast<float>(behind.x()),  static_cast<float>(behind.y()),  static_cast<float>(behind.z())};
  std::vector<float> out(6, -7.f);
  std::vector<CueKind> kind(2, CueKind::kFlow);
  cue.Propose(0, 1, xyz.data(), 2, out.data(), kind.data());
  CHECK(kind == std::vector<CueKind>{CueKind::kUnseen, CueKind::kUnseen});
  CHECK(out == std::vector<float>(6, -7.f));  // left untouched
  FlowCueOptions bad;
  bad.max_disagreement_m = 0;
  CHECK_THROWS_AS(FlowCue(seq, bad), InvalidArgument);
  FlowCueOptions negative;
  negative.neighbour_radius_m = -1;
  CHECK_THROWS_AS(FlowCue(seq, negative), InvalidArgument);
  FlowCueOptions bad_refind;
  bad_refind.refind_min_ncc = 1.5;
  CHECK_THROWS_AS(FlowCue(seq, bad_refind), InvalidArgument);
  bad_refind.refind_min_ncc = 0.9;
  bad_refind.refind_half_px = 0;
  CHECK_THROWS_AS(FlowCue(seq, bad_refind), InvalidArgument);
  FlowCueOptions bad_confirm;
  bad_confirm.confirm_after_held = -1;
  CHECK_THROWS_AS(FlowCue(seq, bad_confirm), InvalidArgument);
  FlowCueOptions bad_rigid;
  bad_rigid.rigid_min_samples = 2;
  CHECK_THROWS_AS(FlowCue(seq, bad_rigid), InvalidArgument);
  bad_rigid.rigid_min_samples = 10;
  bad_rigid.rigid_radius_m = -0.1;
  CHECK_THROWS_AS(FlowCue(seq, bad_rigid), InvalidArgument);
  bad_rigid.rigid_radius_m = 0.2;
  bad_rigid.rigid_flow_px = 0;
  CHECK_THROWS_AS(FlowCue(seq, bad_rigid), InvalidArgument);
  FlowCueOptions bad_iterations;
  bad_iterations.dis_gradient_iterations = 0;
  CHECK_THROWS_WITH(FlowCue(seq, bad_iterations), Catch::Contains("dis_gradient_iterations >= 1"));
  bad_iterations.dis_gradient_iterations = -1;
  bad_iterations.small_frame_variational_iterations = -2;
  CHECK_THROWS_AS(FlowCue(seq, bad_iterations), InvalidArgument);
  for (const double upscale : {0.5, 4.5}) {
    FlowCueOptions bad_upscale;
    bad_upscale.small_frame_upscale = upscale;
    CHECK_THROWS_WITH(FlowCue(seq, bad_upscale), Catch::Contains("small_frame_upscale must be in [1, 4]"));
  }
  FlowCueOptions negative_hidden;
  negative_hidden.hidden_still_px = -1;
  CHECK_THROWS_AS(FlowCue(seq, negative_hidden), InvalidArgument);
}

}  // namespace lt3d::tracker
