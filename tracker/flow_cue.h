// The 2D-flow cue of the 3D tracker (lt3d's, beyond the paper; models/cpu/README.md).
//
// The cpu configuration's cloud holds 2048 points a frame, 11 cm apart: coarser than the motion of
// a moving point between frames, which the point network then recovers only in part. The image
// holds the detail the cloud lacks. For a query at world position x at frame `from`, the cue
// proposes its position at frame `to`:
//   1. project x into the camera of `from`: pixel p, camera depth z;
//   2. the query must be the surface seen there: the depth map at p (nearest pixel) within
//      `visible_tolerance` (relative) of z, else no proposal (an occluded query has no 2D flow);
//   3. dense DIS optical flow (`dis_preset`; on frames of at most 100,000 pixels without DIS's variational
//      refinement and, as an option, on the frames upscaled by `small_frame_upscale`: the eighteenth
//      session's) from `from` to `to` at p (bilinear) gives p'; the flow back from `to` at p' must return
//      within `max_fb_error_px` of p and p' must lie in the image, else no proposal;
//   4. the depth of `to` at p' (edge-aware, the side nearest z) back-projected by the camera of
//      `to` is the proposal (CueKind::kFlow);
//   5. where p' lies within `static_snap_px` of x projected by the camera of `to` (where x would be
//      were it still), the images say x did not move: CueKind::kStill, the proposal x itself;
//   6. where 2. or 3. fails on a query the depth map sees (a hole in it, or the flow's check), the
//      median motion of the visible surface within `neighbour_radius_m` of x, each of its pixels
//      moved as in 3.-4. (CueKind::kNeighbours);
//   7. a query behind the surface its pixel shows (the depth map nearer than z by more than the
//      tolerance), outside the image or behind the camera is CueKind::kUnseen: no proposal.
//   8. where p' lies within `seen_still_px` of the still position s (5.) and the depth map of `to`
//      at s is within `seen_still_tolerance` (relative) of x's camera depth at `to`, the surface x
//      lies on is where x would be were it still: CueKind::kStill. (DIS errs by 0.5-1.5 px on a
//      static surface; on a slanted one that moved 4. by several cm a frame.)
//   9. where p' lies within `hidden_still_px` of s, the depth map of `to` at s is nearer than x by
//      more than the tolerance (x would be hidden at `to` were it still) and p' does not land on
//      that nearer surface, the flow at p was dragged by what comes to hide x: CueKind::kUnseen.
//      (A query on the surface that comes nearer lands on it and keeps its flow.)
//  10. Refind (the sixteenth session's; `lt3d track --no-refind` turns it off), for a query the
//      tracker has moved off its query point q: where q, seen by the camera of `to`, lies on the surface
//      the depth map shows there (within `refind_tolerance`, relative) and the grey patch around
//      it matches the query's first appearance (its patch at the query frame, zero-mean normalised
//      cross-correlation) by at least `refind_min_ncc` and by `refind_margin` more than the patch
//      around the query's current position does, the query is back at q: a static point the
//      chain let drift, found again where it is seen.
//  11. Rigid fit (the seventeenth session's; `lt3d track --no-rigid-fit` turns it off): a proposal
//      by x's own flow (4.) becomes the rigid motion (rotation and translation) of the visible
//      surface within `rigid_radius_m` of x whose flow lies within `rigid_flow_px` of x's, fitted
//      to those pixels each moved as in 3.-4. (Umeyama, without scale; fitted again without the
//      pixels whose residual exceeds 2.5 times the median), applied to x: one pixel's flow errs by
//      a fraction of a pixel, the surface's motion by less. x is found still (5., 8.) only where
//      the fitted motion puts it within the same distance of s too. 6. takes the same fit (of the
//      surface within `neighbour_radius_m`, any flow) in place of its median motion, where at
//      least `rigid_min_samples` pixels take part.
// The tracker applies 1.-9. and 11. to the queries its static gate judges moving (TrackOptions::flow_cue),
// and holds those kStill and, with `hold_unseen`, kUnseen; a query long held moves only on a
// second step's confirmation (`confirm_after_held`); it applies 10. (Refind) after every step to
// every query, the gate's holds included (models/cpu/README.md: what each part measured
// on validation videos).
// Flows are computed once per ordered frame pair; the cue keeps the last few frames and flows it
// used (the tracker walks the video in order), so its memory does not grow with the video, plus
// what a FlowStore it is given holds.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "baselines/dense_flow.h"
#include "core/sequence.h"

namespace lt3d::tracker {

struct FlowCueOptions {
  float max_fb_error_px = 1.5f;      // as the dis baseline's
  float visible_tolerance = 0.03f;   // |depth map - z| <= tolerance * z
  // The tracker keeps the network's motion where the proposal lies farther than this from the
  // network's position (a flow that jumped to another surface); chosen on validation videos
  // (models/cpu/README.md).
  double max_disagreement_m = 0.4;
  // 5.-7. above, each chosen on validation videos; 0 / false turns a part off (these three and the
  // two below off is the cue of the eleventh session).
  double static_snap_px = 0.5;
  double neighbour_radius_m = 0.2;
  int neighbour_min_samples = 5;
  bool hold_unseen = true;
  // 8. and 9. (the thirteenth session's), chosen on the same validation videos; 0 turns each off.
  double seen_still_px = 1.5;
  double seen_still_tolerance = 0.004;
  double hidden_still_px = 4.0;
  // 10.: 0 for refind_min_ncc turns it off. Patches are (2 refind_half_px + 1)^2 grey pixels; a
  // first appearance flatter than `refind_min_std` grey levels (standard deviation) is never
  // re-found.
  double refind_min_ncc = 0.9;
  double refind_margin = 0.1;
  double refind_tolerance = 0.01;
  int refind_half_px = 4;
  double refind_min_std = 2.0;
  // 11.: 0 for rigid_radius_m turns it off.
  double rigid_radius_m = 0.2;
  double rigid_flow_px = 2.0;
  int rigid_min_samples = 10;
  // How the tracker takes the proposals (sixteenth session; 0 turns it off): a query whose position
  // stayed the same for `confirm_after_held` steps in a row moves by a proposal only when the
  // next step's proposal, made from where this one would put it, is taken too (then it moves both
  // steps at once); a single step of flow off a still query, as a flat surface's or an occluder's
  // drag gives, is not taken.
  int confirm_after_held = 8;
  // The DIS parameters of 3. (baselines/dense_flow.h; the cue resolves kAuto for its video's frame
  // size); kAuto since the fourteenth session, kMedium before (models/cpu/README.md).
  DisPreset dis_preset = DisPreset::kAuto;
  // The eighteenth session's option: frames of at most kDisFineMaxPixels pixels (kubric's 256 x 256)
  // upscaled by this before DIS (baselines/dense_flow.h DisFlow; `lt3d track --flow-upscale 2`).
  // 1, the default, computes the flow on the frames themselves: 2 lifts moving points on the
  // validation videos further, for about 1.5 times the tracker's time there, which `lt3d
  // reproduce`'s 12 minutes do not hold (models/cpu/README.md).
  double small_frame_upscale = 1.0;
  // MakeDisFlow's iteration counts for the cue's DIS (-1 keeps the preset's). On frames of at most
  // kDisFineMaxPixels pixels the eighteenth session's cue runs without DIS's variational
  // refinement (0), which smooths the flow of a small moving object into its background's; larger
  // frames keep the preset's 5, which held more static points on a long validation video (chosen
  // on validation videos, models/cpu/README.md). The gradient descent iterations apply to every
  // frame.
  int small_frame_variational_iterations = 0;
  int dis_gradient_iterations = -1;
};

// What the cue found for a query (out_xyz is set for kFlow, kNeighbours and kStill).
enum class CueKind : uint8_t { kNone = 0, kFlow, kNeighbours, kStill, kUnseen };

// Flow fields of one video kept across cues (tracker::FrameCache holds one, so the tracker's methods
// on a video and its two directions compute each flow once), up to a byte budget; past it flows
// are computed on each use. DIS gives the same bits for the same frames, so a kept flow is the
// flow computed anew.
struct FlowStore {
  size_t max_bytes = size_t{256} << 20;
  size_t bytes = 0;
  std::map<std::pair<int, int>, cv::Mat> flows;  // (from, to) -> CV_32FC2
  // The DIS parameters of `flows`: preset, upscale, variational and gradient iterations (a cue
  // with others keeps none).
  std::optional<std::tuple<DisPreset, double, int, int>> flows_preset;
  std::map<int, cv::Mat> depths;                 // frame -> CV_32FC1 (a cue with every flow kept reads no frame)
};

// How the tracker takes the cue's proposals for tracks long held (FlowCueOptions::
// confirm_after_held): a track whose position stayed the same `after` steps in a row does not
// move by its first proposal; the proposal waits, the next step's cue proposes from it, and the
// track moves (both steps at once) only if that proposal is taken too. after = 0: every proposal
// moves its track at once.
class MoveConfirmer {
 public:
  MoveConfirmer(int num_tracks, int after);
  // Where the cue proposes from for track i at this step: its pending position, else `position`.
  const float* From(int i, const float* position) const;
  // Track i's proposal was taken: true if the track moves there now, false if it stays (the
  // proposal pending for the next step).
  bool Take(int i, const float* proposed);
  // Track i takes no proposal this step: a pending one is dropped.
  void Drop(int i);
  // After each step: whether track i's position changed.
  void Moved(int i, bool moved);
  bool Pending(int i) const { return pending_[i] != 0; }
  int After() const { return after_; }

 private:
  int after_;
  std::vector<int> held_;  // steps in a row without a change of position
  std::vector<uint8_t> pending_;
  std::vector<float> pending_xyz_;
};

class FlowCue {
 public:
  // `sequence` (and `store`, when given) must outlive the cue.
  explicit FlowCue(const Sequence& sequence, FlowCueOptions options = {}, FlowStore* store = nullptr);

  // Proposals for n world positions xyz[3k..3k+2] at frame `from`, for frame `to` (any two
  // frames; the tracker asks for neighbours): kind[k], and out_xyz[3k..] where kind[k] is kFlow,
  // kNeighbours or kStill (left untouched elsewhere).
  void Propose(int from, int to, const float* xyz, int64_t n, float* out_xyz, CueKind* kind);

  // 10.: the first appearances of n queries, world positions xyz[3k..] at frame t (their query
  // frame): (2 refind_half_px + 1)^2 floats each, zero-mean and of unit norm; all zero where the
  // patch leaves the image, lies behind the camera or is flatter than refind_min_std.
  std::vector<float> Appearances(int t, const float* xyz, int64_t n);
  // 10.: for n queries at frame t, query points query_xyz[3k..], current positions xyz[3k..] and
  // first appearances appearance[k * PatchSize()..]: refound[k] = 1 where the query is back at its
  // query point, else 0.
  void Refind(int t, const float* query_xyz, const float* xyz, const float* appearance, int64_t n, uint8_t* refound);
  int PatchSize() const { return (2 * options_.refind_half_px + 1) * (2 * options_.refind_half_px + 1); }

  const FlowCueOptions& Options() const { return options_; }
  // Flow fields this cue computed (not those it took from the store).
  int FlowsComputed() const { return flows_computed_; }

 private:
  const cv::Mat& Flow(int from, int to);
  bool StoreHoldsOurFlows();  // the store's flows are of this cue's preset (claims an empty store)

  const Sequence& sequence_;
  FlowCueOptions options_;
  struct FrameImages {
    cv::Mat grey, depth;
  };
  const FrameImages& Images(int t);
  cv::Mat Depth(int t);  // from the store when it holds it
  // The grey patch around pixel p of `grey`, zero-mean and of unit norm, into out (PatchSize());
  // false where it leaves the image or its standard deviation is below refind_min_std.
  bool Patch(const cv::Mat& grey, const Eigen::Vector2d& p, float* out) const;
  // Most recent last; at most kKeep each.
  static constexpr size_t kKeep = 4;
  std::vector<std::pair<std::pair<int, int>, cv::Mat>> flows_;
  std::vector<std::pair<int, FrameImages>> frames_;
  int flows_computed_ = 0;
  FlowStore* store_ = nullptr;
};

}  // namespace lt3d::tracker
