#include "baselines/tracker2d.h"

#include <memory>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/progress.h"

namespace lt3d {

cv::Mat GreyFrame(const Sequence& seq, int t) {
  const FrameData frame = seq.Frame(t);
  LT3D_CHECK_INPUT(!frame.rgb.empty() && frame.rgb.type() == CV_8UC3,
                   FormatError,
                   "sequence {}: frame {} has no CV_8UC3 RGB image (the 2D trackers need one)",
                   seq.name,
                   t);
  LT3D_CHECK_INPUT(frame.rgb.cols == seq.width && frame.rgb.rows == seq.height,
                   FormatError,
                   "sequence {}: frame {} is {}x{}, expected {}x{}",
                   seq.name,
                   t,
                   frame.rgb.cols,
                   frame.rgb.rows,
                   seq.width,
                   seq.height);
  cv::Mat grey;
  cv::cvtColor(frame.rgb, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

void CheckQueries(const TrackSet& queries, int num_frames, const std::string& who) {
  const size_t n = static_cast<size_t>(queries.num_tracks);
  LT3D_CHECK_INPUT(queries.query_frame.size() == n && queries.query_uv.size() == 2 * n,
                   InvalidArgument,
                   "{}: queries need N = {} query frames and N x 2 query uvs (got {} and {})",
                   who,
                   n,
                   queries.query_frame.size(),
                   queries.query_uv.size());
  for (size_t i = 0; i < n; ++i) {
    const int t = queries.query_frame[i];
    LT3D_CHECK_INPUT(t >= -1 && t < num_frames,
                     InvalidArgument,
                     "{}: query {} is at frame {}, outside the sequence's {} frames",
                     who,
                     i,
                     t,
                     num_frames);
  }
}

TrackSet InitTracks2D(const TrackSet& queries, int num_frames) {
  TrackSet out(queries.num_tracks, num_frames);
  out.query_frame = queries.query_frame;
  out.query_uv = queries.query_uv;
  if (queries.query_xyz.size() == out.query_xyz.size()) out.query_xyz = queries.query_xyz;
  for (int i = 0; i < out.num_tracks; ++i) {
    const int t_query = out.query_frame[i];
    for (int t = 0; t < num_frames; ++t) {
      const size_t k = out.Index(i, t);
      out.uv[2 * k] = queries.query_uv[2 * i];
      out.uv[2 * k + 1] = queries.query_uv[2 * i + 1];
      out.occluded[k] = t == t_query ? 0 : 1;
      out.valid[k] = t_query >= 0 ? 1 : 0;
    }
  }
  return out;
}

TrackSet SweepPairwise(const Sequence& seq,
                       const TrackSet& queries,
                       const PairStepFn& step,
                       const std::string& progress_label) {
  const int num_frames = seq.NumFrames();
  CheckQueries(queries, num_frames, "sequence " + seq.name);
  TrackSet out = InitTracks2D(queries, num_frames);

  std::vector<std::vector<int>> starting(num_frames);
  int t_min = num_frames, t_max = -1;
  for (int i = 0; i < queries.num_tracks; ++i) {
    const int t = queries.query_frame[i];
    if (t < 0) continue;
    starting[t].push_back(i);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  if (t_max < 0) return out;

  std::unique_ptr<Progress> progress;
  if (!progress_label.empty()) {
    progress = std::make_unique<Progress>(progress_label, (num_frames - 1 - t_min) + t_max);
  }
  for (const int dir : {+1, -1}) {
    const int t_start = dir > 0 ? t_min : t_max;
    const int t_end = dir > 0 ? num_frames - 1 : 0;
    if (t_start == t_end) continue;
    std::vector<int> active;
    std::vector<cv::Point2f> points;
    auto activate = [&](int t) {
      for (const int i : starting[t]) {
        active.push_back(i);
        points.emplace_back(queries.query_uv[2 * i], queries.query_uv[2 * i + 1]);
      }
    };
    cv::Mat grey_from = GreyFrame(seq, t_start);
    activate(t_start);
    std::vector<StepStatus> status;
    for (int t = t_start; t != t_end; t += dir) {
      const int t_next = t + dir;
      const bool all_activated = dir > 0 ? t >= t_max : t <= t_min;
      if (active.empty() && all_activated) break;
      cv::Mat grey_to = GreyFrame(seq, t_next);
      if (!active.empty()) {
        std::vector<cv::Point2f> moved = points;
        status.assign(active.size(), StepStatus::kVisible);
        step(grey_from, grey_to, &moved, &status);
        size_t kept = 0;
        for (size_t k = 0; k < active.size(); ++k) {
          const int i = active[k];
          if (status[k] == StepStatus::kLost) {
            // Re-detection-free: the track rests at its last position, occluded, to the end.
            for (int s = t_next; s != t_end + dir; s += dir) {
              const size_t idx = out.Index(i, s);
              out.uv[2 * idx] = points[k].x;
              out.uv[2 * idx + 1] = points[k].y;
              out.occluded[idx] = 1;
            }
            continue;
          }
          const size_t idx = out.Index(i, t_next);
          out.uv[2 * idx] = moved[k].x;
          out.uv[2 * idx + 1] = moved[k].y;
          out.occluded[idx] = status[k] == StepStatus::kOccluded ? 1 : 0;
          active[kept] = i;
          points[kept] = moved[k];
          ++kept;
        }
        active.resize(kept);
        points.resize(kept);
      }
      activate(t_next);
      grey_from = grey_to;
      if (progress) progress->Tick();
    }
  }
  if (progress) progress->Finish();
  return out;
}

}  // namespace lt3d
