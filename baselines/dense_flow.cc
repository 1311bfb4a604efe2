#include "baselines/dense_flow.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"
#include "core/parallel.h"

namespace lt3d {

DisPreset ParseDisPreset(const std::string& name) {
  if (name == "ultrafast") return DisPreset::kUltrafast;
  if (name == "fast") return DisPreset::kFast;
  if (name == "medium") return DisPreset::kMedium;
  if (name == "medium-full") return DisPreset::kMediumFull;
  if (name == "fine") return DisPreset::kFine;
  if (name == "auto") return DisPreset::kAuto;
  throw InvalidArgument(fmt::format(
      "unknown DIS preset '{}' (expected ultrafast, fast, medium, medium-full, fine or auto)",
      name));
}

std::string DisPresetName(DisPreset preset) {
  switch (preset) {
    case DisPreset::kUltrafast:
      return "ultrafast";
    case DisPreset::kFast:
      return "fast";
    case DisPreset::kMedium:
      return "medium";
    case DisPreset::kMediumFull:
      return "medium-full";
    case DisPreset::kFine:
      return "fine";
    case DisPreset::kAuto:
      return "auto";
  }
  return "auto";
}

DisPreset ResolveDisPreset(DisPreset preset, int width, int height) {
  if (preset != DisPreset::kAuto) return preset;
  return int64_t{width} * height <= kDisFineMaxPixels ? DisPreset::kFine : DisPreset::kMediumFull;
}

namespace {

cv::Ptr<cv::DISOpticalFlow> MakePresetDisFlow(DisPreset preset) {
  switch (preset) {
    case DisPreset::kUltrafast:
      return cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_ULTRAFAST);
    case DisPreset::kFast:
      return cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
    case DisPreset::kMedium:
      return cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
    case DisPreset::kMediumFull:
    case DisPreset::kFine:
      break;
    case DisPreset::kAuto:
      LT3D_ASSERT(!"MakeDisFlow: resolve kAuto first (ResolveDisPreset)");
  }
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  dis->setFinestScale(0);  // both run to full resolution
  if (preset == DisPreset::kFine) {
    dis->setPatchSize(4);
    dis->setPatchStride(1);
  }
  return dis;
}

}  // namespace

cv::Ptr<cv::DISOpticalFlow> MakeDisFlow(DisPreset preset,
                                        int variational_iterations,
                                        int gradient_iterations) {
  cv::Ptr<cv::DISOpticalFlow> dis = MakePresetDisFlow(preset);
  if (variational_iterations >= 0) dis->setVariationalRefinementIterations(variational_iterations);
  if (gradient_iterations >= 0) dis->setGradientDescentIterations(gradient_iterations);
  return dis;
}

double ResolveDisUpscale(double upscale, int width, int height) {
  return int64_t{width} * height <= kDisFineMaxPixels ? upscale : 1.0;
}

cv::Mat DisFlow(cv::DISOpticalFlow& dis, const cv::Mat& from, const cv::Mat& to, double upscale) {
  LT3D_ASSERT(upscale >= 1);
  cv::Mat flow;
  if (upscale == 1) {
    dis.calc(from, to, flow);
    return flow;
  }
  cv::Mat big_from, big_to, big_flow;
  cv::resize(from, big_from, cv::Size(), upscale, upscale, cv::INTER_CUBIC);
  cv::resize(to, big_to, cv::Size(), upscale, upscale, cv::INTER_CUBIC);
  dis.calc(big_from, big_to, big_flow);
  cv::resize(big_flow, flow, from.size(), 0, 0, cv::INTER_AREA);
  flow *= 1.0 / upscale;
  return flow;
}

std::string DisOptions::Validate() const {
  if (!(max_fb_error_px > 0))
    return fmt::format("DIS max_fb_error_px must be > 0, got {}", max_fb_error_px);
  if (!(small_frame_upscale >= 1 && small_frame_upscale <= 4))
    return fmt::format("DIS small_frame_upscale must be in [1, 4], got {}", small_frame_upscale);
  if (variational_iterations < -1 || gradient_iterations < -1 || gradient_iterations == 0)
    return fmt::format(
        "DIS variational_iterations must be >= 0 (or -1, the preset's) and gradient_iterations >= 1 "
        "(or -1), got {} and {}",
        variational_iterations,
        gradient_iterations);
  return "";
}

cv::Point2f SampleFlowBilinear(const cv::Mat& flow, float u, float v) {
  LT3D_ASSERT(flow.type() == CV_32FC2 && !flow.empty());
  const float x = std::clamp(u, 0.f, static_cast<float>(flow.cols - 1));
  const float y = std::clamp(v, 0.f, static_cast<float>(flow.rows - 1));
  const int x0 = std::min(static_cast<int>(x), flow.cols - 1),
            y0 = std::min(static_cast<int>(y), flow.rows - 1);
  const int x1 = std::min(x0 + 1, flow.cols - 1), y1 = std::min(y0 + 1, flow.rows - 1);
  const float ax = x - x0, ay = y - y0;
  const auto& f00 = flow.at<cv::Point2f>(y0, x0);
  const auto& f01 = flow.at<cv::Point2f>(y0, x1);
  const auto& f10 = flow.at<cv::Point2f>(y1, x0);
  const auto& f11 = flow.at<cv::Point2f>(y1, x1);
  return (1 - ay) * ((1 - ax) * f00 + ax * f01) + ay * ((1 - ax) * f10 + ax * f11);
}

DisFlowTracker::DisFlowTracker(DisOptions options) : options_(std::move(options)) {
  const std::string why = options_.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "{}", why);
}

TrackSet DisFlowTracker::Track(const Sequence& seq, const TrackSet& queries) const {
  const cv::Ptr<cv::DISOpticalFlow> dis =
      MakeDisFlow(ResolveDisPreset(options_.preset, seq.width, seq.height),
                  options_.variational_iterations,
                  options_.gradient_iterations);
  const double upscale = ResolveDisUpscale(options_.small_frame_upscale, seq.width, seq.height);
  const float max_fb = options_.max_fb_error_px;
  auto step = [&](const cv::Mat& grey_from,
                  const cv::Mat& grey_to,
                  std::vector<cv::Point2f>* points,
                  std::vector<StepStatus>* status) {
    const cv::Mat flow_forward = DisFlow(*dis, grey_from, grey_to, upscale);
    const cv::Mat flow_backward = DisFlow(*dis, grey_to, grey_from, upscale);
    const float w = static_cast<float>(grey_to.cols), h = static_cast<float>(grey_to.rows);
    ParallelFor(0, static_cast<std::ptrdiff_t>(points->size()), [&](std::ptrdiff_t k) {
      const cv::Point2f p = (*points)[k];
      const cv::Point2f f = SampleFlowBilinear(flow_forward, p.x, p.y);
      const cv::Point2f q = p + f;
      const cv::Point2f b = SampleFlowBilinear(flow_backward, q.x, q.y);
      const bool inside = q.x >= -0.5f && q.y >= -0.5f && q.x < w - 0.5f && q.y < h - 0.5f;
      const bool consistent = std::hypot(f.x + b.x, f.y + b.y) <= max_fb;
      (*points)[k] = q;
      (*status)[k] = inside && consistent ? StepStatus::kVisible : StepStatus::kOccluded;
    });
  };
  return SweepPairwise(seq, queries, step, options_.progress_label);
}

}  // namespace lt3d
