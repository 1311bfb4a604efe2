// 2D point trackers used as the first half of the "2D-lifted" baselines (protocols.md): each one
// takes a sequence and per-track queries (TrackSet::query_frame + query_uv) and returns 2D tracks
// for every frame, which the lifting module then back-projects to 3D.
//
// Conventions: pixel coordinates follow OpenCV (centre of the top-left pixel at (0, 0)). The
// returned TrackSet has the queries' shape (N tracks, T = sequence frames), the queries copied,
// uv / occluded filled for every frame, xyz zero (2D only) and valid = 1, except for tracks whose
// query_frame is -1 (never visible in the GT, see TrackSet::SetQueriesToFirstVisible): those are
// not tracked, stay at their query_uv, occluded and valid = 0 in every frame. At its query frame a
// track is at its query_uv and visible (external predictions keep the file's values there).
//
// Frames are read lazily: the frame-to-frame trackers hold at most two grey frames at a time and
// read each frame once per sweep direction (forward from the earliest query frame, then backward
// from the latest one when any query lies after frame 0).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/sequence.h"
#include "core/tracks.h"

namespace lt3d {

class Tracker2D {
 public:
  virtual ~Tracker2D() = default;
  // Short name used in method names ("klt", "dis", "oracle2d", "external").
  virtual std::string Name() const = 0;
  // 2D tracks of every query over all frames of `seq`. Throws InvalidArgument when a query frame
  // lies outside the sequence or the query arrays do not have N entries.
  virtual TrackSet Track(const Sequence& seq, const TrackSet& queries) const = 0;
};

// Frame t of `seq` as a CV_8UC1 grey image (from the RGB image). FormatError when the frame has
// no CV_8UC3 image of the sequence's size.
cv::Mat GreyFrame(const Sequence& seq, int t);

// Throws InvalidArgument unless `queries` has N query frames / uvs and every query frame is -1
// or inside [0, num_frames).
void CheckQueries(const TrackSet& queries, int num_frames, const std::string& who);

// The output TrackSet described in the header comment, with every active track at its query_uv
// in every frame, visible at its query frame and occluded elsewhere.
TrackSet InitTracks2D(const TrackSet& queries, int num_frames);

// What a frame-to-frame step says about one point at the next frame.
enum class StepStatus : uint8_t {
  kVisible,   // tracked and visible
  kOccluded,  // tracked (the position moved on) but predicted occluded
  kLost,      // tracking failed: the point stays where it was and is occluded from now on
};

// Moves `points` (positions in the frame `grey_from`) to the frame `grey_to`, writing one status
// per point. Positions of kLost points are ignored (the sweep keeps their last position).
using PairStepFn = std::function<void(const cv::Mat& grey_from,
                                      const cv::Mat& grey_to,
                                      std::vector<cv::Point2f>* points,
                                      std::vector<StepStatus>* status)>;

// Runs `step` over consecutive frames forward from the earliest query frame and backward from
// the latest one, activating each query at its frame with its query_uv, and fills the tracks
// (InitTracks2D's layout). A lost track keeps its last position, occluded, for the rest of that
// direction. Each frame is read once per direction; `progress_label` (empty = none) labels a
// progress bar over the frame steps.
TrackSet SweepPairwise(const Sequence& seq,
                       const TrackSet& queries,
                       const PairStepFn& step,
                       const std::string& progress_label);

}  // namespace lt3d
