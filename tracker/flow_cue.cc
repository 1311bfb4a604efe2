#include "tracker/flow_cue.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "baselines/dense_flow.h"
#include "core/error.h"
#include "lifting/depth_sampling.h"

namespace lt3d::tracker {

FlowCue::FlowCue(const Sequence& sequence, FlowCueOptions options, FlowStore* store)
    : sequence_(sequence), options_(options), store_(store) {
  LT3D_CHECK_INPUT(options_.max_fb_error_px > 0 && options_.visible_tolerance > 0 && options_.max_disagreement_m > 0,
                   InvalidArgument,
                   "flow cue: max_fb_error_px, visible_tolerance and max_disagreement_m must be > 0 (got {}, {} and {})",
                   options_.max_fb_error_px, options_.visible_tolerance, options_.max_disagreement_m);
}

const FlowCue::FrameImages& FlowCue::Images(int t) {
  for (const auto& [frame, images] : frames_) {
    if (frame == t) return images;
  }
  if (frames_.size() >= kKeep) frames_.erase(frames_.begin());
  FrameData frame = sequence_.Frame(t);  // one read (and decode) of the frame for both images
  LT3D_CHECK_INPUT(frame.rgb.type() == CV_8UC3 && frame.rgb.cols == sequence_.width && frame.rgb.rows == sequence_.height,
                   FormatError, "sequence {}: frame {} has no CV_8UC3 RGB image of {}x{} (the flow cue needs one)",
                   sequence_.name, t, sequence_.width, sequence_.height);
  LT3D_CHECK_INPUT(frame.depth.type() == CV_32FC1 && frame.depth.size() == frame.rgb.size(), FormatError,
                   "sequence {}: frame {} has no CV_32FC1 depth map of the RGB image's size (the flow cue needs one)",
                   sequence_.name, t);
  FrameImages images;
  cv::cvtColor(frame.rgb, images.grey, cv::COLOR_RGB2GRAY);  // as the 2D trackers' GreyFrame
  images.depth = frame.depth;
  frames_.emplace_back(t, std::move(images));
  return frames_.back().second;
}

cv::Mat FlowCue::Depth(int t) {
  if (store_) {
    auto kept = store_->depths.find(t);
    if (kept != store_->depths.end()) return kept->second;
  }
  cv::Mat depth = Images(t).depth;
  const size_t bytes = depth.total() * depth.elemSize();
  if (store_ && store_->bytes + bytes <= store_->max_bytes) {
    store_->depths.emplace(t, depth);
    store_->bytes += bytes;
  }
  return depth;
}

const cv::Mat& FlowCue::Flow(int from, int to) {
  const std::pair<int, int> key{from, to};
  for (const auto& [pair, flow] : flows_) {
    if (pair == key) return flow;
  }
  if (store_) {
    auto kept = store_->flows.find(key);
    if (kept != store_->flows.end()) {
      if (flows_.size() >= kKeep) flows_.erase(flows_.begin());
      flows_.emplace_back(key, kept->second);
      return flows_.back().second;
    }
  }
  // DIS medium, as the dis baseline (baselines/dense_flow.h).
  const cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  const cv::Mat grey_from = Images(from).grey;  // shares the pixels; Images may evict
  const cv::Mat grey_to = Images(to).grey;
  cv::Mat flow;
  dis->calc(grey_from, grey_to, flow);
  ++flows_computed_;
  const size_t bytes = flow.total() * flow.elemSize();
  if (store_ && store_->bytes + bytes <= store_->max_bytes) {
    store_->flows.emplace(key, flow);
    store_->bytes += bytes;
  }
  if (flows_.size() >= kKeep) flows_.erase(flows_.begin());
  flows_.emplace_back(key, std::move(flow));
  return flows_.back().second;
}

void FlowCue::Propose(int from, int to, const float* xyz, int64_t n, float* out_xyz, uint8_t* valid) {
  const Camera& cam_from = sequence_.cameras.at(from);
  const Camera& cam_to = sequence_.cameras.at(to);
  const cv::Mat forward = Flow(from, to);    // shared pixels: later calls may evict the entries
  const cv::Mat backward = Flow(to, from);
  const cv::Mat depth_from = Depth(from);
  const cv::Mat depth_to = Depth(to);
  const DepthView view_to = DepthView::FromMat(depth_to);
  DepthSampleOptions edge;
  edge.interp = Interp::kEdgeAware;
  const Rigid3 world_from_to = cam_to.cam_from_world.Inverse();
  for (int64_t k = 0; k < n; ++k) {
    valid[k] = 0;
    const Eigen::Vector3d x = Eigen::Vector3d(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
    const Eigen::Vector3d x_in_cam = cam_from.cam_from_world * x;
    if (!(x_in_cam.z() > 0)) continue;
    const Eigen::Vector2d p = cam_from.intrinsics.Project(x_in_cam);
    if (!cam_from.intrinsics.InImage(p.x(), p.y())) continue;
    const int px = std::clamp(static_cast<int>(std::lround(p.x())), 0, depth_from.cols - 1);
    const int py = std::clamp(static_cast<int>(std::lround(p.y())), 0, depth_from.rows - 1);
    const float seen = depth_from.at<float>(py, px);
    if (!(std::isfinite(seen) && seen > 0) ||
        std::abs(seen - x_in_cam.z()) > options_.visible_tolerance * x_in_cam.z()) {
      continue;
    }
    const cv::Point2f f = SampleFlowBilinear(forward, static_cast<float>(p.x()), static_cast<float>(p.y()));
    const float u1 = static_cast<float>(p.x()) + f.x, v1 = static_cast<float>(p.y()) + f.y;
    if (!cam_to.intrinsics.InImage(u1, v1)) continue;
    const cv::Point2f b = SampleFlowBilinear(backward, u1, v1);
    if (std::hypot(f.x + b.x, f.y + b.y) > options_.max_fb_error_px) continue;
    const DepthSample z1 = SampleDepth(view_to, u1, v1, edge, static_cast<float>(x_in_cam.z()));
    if (!z1.z) continue;
    const Eigen::Vector3d moved = world_from_to * cam_to.intrinsics.Unproject(u1, v1, *z1.z);
    for (int c = 0; c < 3; ++c) out_xyz[3 * k + c] = static_cast<float>(moved[c]);
    valid[k] = 1;
  }
}

}  // namespace lt3d::tracker
