// Tests of tracker::FlowCue (tracker/flow_cue.h): from GT positions at frame t, its proposals for
// frame t + 1 follow the moving points, leave the static ones where they are, and it proposes
// nothing for points occluded at t.
#include <algorithm>
#include <cmath>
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

struct CueCounts {
  std::vector<double> moving_error, moving_shift, static_error;
  long moving = 0, moving_proposed = 0, occluded = 0, occluded_proposed = 0;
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
    std::vector<uint8_t> valid(track.size());
    cue.Propose(t, t + 1, xyz.data(), static_cast<int64_t>(track.size()), out.data(), valid.data());
    for (size_t r = 0; r < track.size(); ++r) {
      const int i = track[r];
      if (gt.Occluded(i, t)) {
        ++c.occluded;
        c.occluded_proposed += valid[r];
        continue;
      }
      if (gt.Occluded(i, t + 1)) continue;
      const double shift = (gt.Xyz(i, t + 1) - gt.Xyz(i, t)).cast<double>().norm();
      const bool moving = shift > 0.02;
      if (moving) {
        ++c.moving;
        c.moving_proposed += valid[r];
      }
      if (!valid[r]) continue;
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
  INFO("moving: " << c.moving_proposed << " of " << c.moving << " proposed, median error " << moving_error
                  << " m against a median shift of " << moving_shift << " m; static median error " << static_error
                  << " m; occluded: " << c.occluded_proposed << " of " << c.occluded << " proposed");
  CHECK(c.moving > 200);
  CHECK(c.occluded > 100);
  // Held still, a moving point's error is its shift, and moved half-way half of it: the cue must
  // recover most of it (measured: 0.026 m against a median shift of 0.128 m).
  CHECK(moving_error < 0.4 * moving_shift);
  CHECK(c.moving_proposed > 0.5 * c.moving);
  // A static point stays within millimetres (measured 2.7 mm: depth and flow are exact up to
  // interpolation); a flow that slid onto a neighbouring surface would put it centimetres off.
  CHECK(static_error < 0.008);
  // A point occluded at t is not the surface its pixel shows: no proposal, up to occluders
  // within the 3% depth tolerance (measured 16 of 339; without the depth check, every one).
  CHECK(c.occluded_proposed < 0.1 * c.occluded);
  CHECK(cue.FlowsComputed() == 2 * (seq.NumFrames() - 1));
}

TEST_CASE("flow_cue_store_shares_flows_with_the_bits_of_computing_them_again", "[tracker]") {
  const Sequence seq = Video(4244, 4, 64);
  const TrackSet& gt = *seq.gt;
  auto propose = [&](FlowCue& cue, int from, int to) {
    std::vector<float> xyz, out(3 * gt.num_tracks, 0.f);
    for (int i = 0; i < gt.num_tracks; ++i) {
      for (int k = 0; k < 3; ++k) xyz.push_back(gt.Xyz(i, from)[k]);
    }
    std::vector<uint8_t> valid(gt.num_tracks);
    cue.Propose(from, to, xyz.data(), gt.num_tracks, out.data(), valid.data());
    return std::make_pair(out, valid);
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
  CHECK(std::count(a.second.begin(), a.second.end(), 1) > 0);
  // Past the budget nothing more is kept, and flows are computed anew.
  FlowStore small;
  small.max_bytes = 1;
  FlowCue tight(seq, {}, &small);
  CHECK(propose(tight, 0, 1) == a);
  CHECK(small.flows.empty());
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
  std::vector<uint8_t> valid(2, 1);
  cue.Propose(0, 1, xyz.data(), 2, out.data(), valid.data());
  CHECK(valid == std::vector<uint8_t>{0, 0});
  CHECK(out == std::vector<float>(6, -7.f));  // left untouched
  FlowCueOptions bad;
  bad.max_disagreement_m = 0;
  CHECK_THROWS_AS(FlowCue(seq, bad), InvalidArgument);
}

}  // namespace lt3d::tracker
