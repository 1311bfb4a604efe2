#include "baselines/klt.h"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"

namespace lt3d {

std::string KltOptions::Validate() const {
  if (window < 3 || window % 2 == 0)
    return fmt::format("KLT window must be odd and >= 3, got {}", window);
  if (levels < 1) return fmt::format("KLT levels must be >= 1, got {}", levels);
  if (max_iterations < 1)
    return fmt::format("KLT max_iterations must be >= 1, got {}", max_iterations);
  if (!(epsilon > 0)) return fmt::format("KLT epsilon must be > 0, got {}", epsilon);
  if (!(min_eigen_threshold > 0)) return "KLT min_eigen_threshold must be > 0";
  if (!(max_fb_error_px > 0))
    return fmt::format("KLT max_fb_error_px must be > 0, got {}", max_fb_error_px);
  if (!(max_lk_error > 0)) return fmt::format("KLT max_lk_error must be > 0, got {}", max_lk_error);
  return "";
}

KltTracker::KltTracker(KltOptions options) : options_(std::move(options)) {
  const std::string why = options_.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "{}", why);
}

TrackSet KltTracker::Track(const Sequence& seq, const TrackSet& queries) const {
  const KltOptions& o = options_;
  const cv::Size window(o.window, o.window);
  const cv::TermCriteria criteria(
      cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o.max_iterations, o.epsilon);
  auto step = [&](const cv::Mat& grey_from,
                  const cv::Mat& grey_to,
                  std::vector<cv::Point2f>* points,
                  std::vector<StepStatus>* status) {
    const std::vector<cv::Point2f> start = *points;
    std::vector<cv::Point2f> moved, back;
    std::vector<uint8_t> ok_forward, ok_backward;
    std::vector<float> error_forward, error_backward;
    cv::calcOpticalFlowPyrLK(grey_from,
                             grey_to,
                             start,
                             moved,
                             ok_forward,
                             error_forward,
                             window,
                             o.levels - 1,
                             criteria,
                             0,
                             o.min_eigen_threshold);
    cv::calcOpticalFlowPyrLK(grey_to,
                             grey_from,
                             moved,
                             back,
                             ok_backward,
                             error_backward,
                             window,
                             o.levels - 1,
                             criteria,
                             0,
                             o.min_eigen_threshold);
    const float w = static_cast<float>(grey_to.cols), h = static_cast<float>(grey_to.rows);
    for (size_t k = 0; k < start.size(); ++k) {
      const cv::Point2f p = moved[k];
      const float fb = std::hypot(back[k].x - start[k].x, back[k].y - start[k].y);
      const bool inside = p.x >= -0.5f && p.y >= -0.5f && p.x < w - 0.5f && p.y < h - 0.5f;
      const bool lost = !ok_forward[k] || !ok_backward[k] || !(fb <= o.max_fb_error_px) ||
                        !(error_forward[k] <= o.max_lk_error) || !inside;
      (*status)[k] = lost ? StepStatus::kLost : StepStatus::kVisible;
      (*points)[k] = p;
    }
  };
  return SweepPairwise(seq, queries, step, o.progress_label);
}

}  // namespace lt3d
