#include "tracker/flow_cue.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "baselines/dense_flow.h"
#include "core/error.h"
#include "lifting/depth_sampling.h"

namespace lt3d::tracker {

MoveConfirmer::MoveConfirmer(int num_tracks, int after)
    : after_(after), held_(num_tracks, 0), pending_(num_tracks, 0), pending_xyz_(3 * static_cast<size_t>(num_tracks), 0.f) {
  LT3D_CHECK_INPUT(num_tracks >= 0 && after >= 0, InvalidArgument,
                   "move confirmer: num_tracks and after must be >= 0 (got {} and {})", num_tracks, after);
}

const float* MoveConfirmer::From(int i, const float* position) const {
  return pending_.at(i) ? &pending_xyz_[3 * static_cast<size_t>(i)] : position;
}

bool MoveConfirmer::Take(int i, const float* proposed) {
  if (pending_.at(i)) {
    pending_[i] = 0;
    return true;
  }
  if (after_ == 0 || held_[i] < after_) return true;
  pending_[i] = 1;
  std::copy_n(proposed, 3, &pending_xyz_[3 * static_cast<size_t>(i)]);
  return false;
}

void MoveConfirmer::Drop(int i) { pending_.at(i) = 0; }

void MoveConfirmer::Moved(int i, bool moved) { held_.at(i) = moved ? 0 : held_[i] + 1; }

FlowCue::FlowCue(const Sequence& sequence, FlowCueOptions options, FlowStore* store)
    : sequence_(sequence), options_(options), store_(store) {
  options_.dis_preset = ResolveDisPreset(options_.dis_preset, sequence.width, sequence.height);
  LT3D_CHECK_INPUT(options_.small_frame_upscale >= 1 && options_.small_frame_upscale <= 4, InvalidArgument,
                   "flow cue: small_frame_upscale must be in [1, 4] (got {})", options_.small_frame_upscale);
  LT3D_CHECK_INPUT(options_.small_frame_variational_iterations >= -1 && options_.dis_gradient_iterations >= -1 &&
                       options_.dis_gradient_iterations != 0,
                   InvalidArgument,
                   "flow cue: small_frame_variational_iterations must be >= 0 (or -1, the preset's) and dis_gradient_iterations "
                   ">= 1 (or -1), got {} and {}",
                   options_.small_frame_variational_iterations, options_.dis_gradient_iterations);
  options_.small_frame_upscale = ResolveDisUpscale(options_.small_frame_upscale, sequence.width, sequence.height);
  if (int64_t{sequence.width} * sequence.height > kDisFineMaxPixels) options_.small_frame_variational_iterations = -1;
  LT3D_CHECK_INPUT(options_.max_fb_error_px > 0 && options_.visible_tolerance > 0 && options_.max_disagreement_m > 0,
                   InvalidArgument,
                   "flow cue: max_fb_error_px, visible_tolerance and max_disagreement_m must be > 0 (got {}, {} and {})",
                   options_.max_fb_error_px, options_.visible_tolerance, options_.max_disagreement_m);
  LT3D_CHECK_INPUT(options_.static_snap_px >= 0 && options_.neighbour_radius_m >= 0 && options_.neighbour_min_samples >= 1,
                   InvalidArgument,
                   "flow cue: static_snap_px and neighbour_radius_m must be >= 0 and neighbour_min_samples >= 1 (got {}, {} "
                   "and {})",
                   options_.static_snap_px, options_.neighbour_radius_m, options_.neighbour_min_samples);
  LT3D_CHECK_INPUT(options_.seen_still_px >= 0 && options_.seen_still_tolerance >= 0 && options_.hidden_still_px >= 0,
                   InvalidArgument, "flow cue: seen_still_px, seen_still_tolerance and hidden_still_px must be >= 0 (got {}, {} and {})",
                   options_.seen_still_px, options_.seen_still_tolerance, options_.hidden_still_px);
  LT3D_CHECK_INPUT(options_.refind_min_ncc >= 0 && options_.refind_min_ncc <= 1 && options_.refind_margin >= 0 &&
                       options_.refind_tolerance > 0 && options_.refind_half_px >= 1 && options_.refind_half_px <= 16 &&
                       options_.refind_min_std >= 0,
                   InvalidArgument,
                   "flow cue: refind_min_ncc must be in [0, 1], refind_margin and refind_min_std >= 0, refind_tolerance > 0 "
                   "and refind_half_px in [1, 16] (got {}, {}, {}, {} and {})",
                   options_.refind_min_ncc, options_.refind_margin, options_.refind_min_std, options_.refind_tolerance,
                   options_.refind_half_px);
  LT3D_CHECK_INPUT(options_.rigid_radius_m >= 0 && options_.rigid_flow_px > 0 && options_.rigid_min_samples >= 3,
                   InvalidArgument,
                   "flow cue: rigid_radius_m must be >= 0, rigid_flow_px > 0 and rigid_min_samples >= 3 (got {}, {} and {})",
                   options_.rigid_radius_m, options_.rigid_flow_px, options_.rigid_min_samples);
  LT3D_CHECK_INPUT(options_.confirm_after_held >= 0, InvalidArgument, "flow cue: confirm_after_held must be >= 0 (got {})",
                   options_.confirm_after_held);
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

bool FlowCue::Patch(const cv::Mat& grey, const Eigen::Vector2d& p, float* out) const {
  const int h = options_.refind_half_px;
  if (!(p.x() >= h && p.y() >= h && p.x() <= grey.cols - 1 - h && p.y() <= grey.rows - 1 - h)) return false;
  const int x0 = std::min(static_cast<int>(std::floor(p.x())), grey.cols - 2);
  const int y0 = std::min(static_cast<int>(std::floor(p.y())), grey.rows - 2);
  const double ax = p.x() - x0, ay = p.y() - y0;
  double sum = 0;
  int k = 0;
  for (int dy = -h; dy <= h; ++dy) {
    for (int dx = -h; dx <= h; ++dx) {
      // Bilinear at p + (dx, dy); the 2 x 2 block stays inside the image (p is h from each side).
      const int x = std::clamp(x0 + dx, 0, grey.cols - 2), y = std::clamp(y0 + dy, 0, grey.rows - 2);
      const uint8_t* r0 = grey.ptr<uint8_t>(y);
      const uint8_t* r1 = grey.ptr<uint8_t>(y + 1);
      const double value = (1 - ay) * ((1 - ax) * r0[x] + ax * r0[x + 1]) + ay * ((1 - ax) * r1[x] + ax * r1[x + 1]);
      out[k++] = static_cast<float>(value);
      sum += value;
    }
  }
  const double mean = sum / k;
  double norm2 = 0;
  for (int i = 0; i < k; ++i) norm2 += (out[i] - mean) * (out[i] - mean);
  if (!(std::sqrt(norm2 / k) >= std::max(options_.refind_min_std, 1e-6))) return false;
  const double scale = 1 / std::sqrt(norm2);
  for (int i = 0; i < k; ++i) out[i] = static_cast<float>((out[i] - mean) * scale);
  return true;
}

std::vector<float> FlowCue::Appearances(int t, const float* xyz, int64_t n) {
  const int size = PatchSize();
  std::vector<float> out(static_cast<size_t>(n) * size, 0.f);
  const Camera& cam = sequence_.cameras.at(t);
  const cv::Mat grey = Images(t).grey;
  for (int64_t k = 0; k < n; ++k) {
    const Eigen::Vector3d x_in_cam = cam.cam_from_world * Eigen::Vector3d(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
    float* patch = out.data() + k * size;
    if (!(x_in_cam.z() > 0) || !Patch(grey, cam.intrinsics.Project(x_in_cam), patch)) std::fill_n(patch, size, 0.f);
  }
  return out;
}

void FlowCue::Refind(int t, const float* query_xyz, const float* xyz, const float* appearance, int64_t n,
                     uint8_t* refound) {
  std::fill_n(refound, n, uint8_t{0});
  if (!(options_.refind_min_ncc > 0) || n == 0) return;
  const int size = PatchSize();
  const Camera& cam = sequence_.cameras.at(t);
  const cv::Mat grey = Images(t).grey;
  const cv::Mat depth = Depth(t);
  std::vector<float> patch(size);
  auto ncc = [&](const float* a) {
    double dot = 0;
    for (int i = 0; i < size; ++i) dot += a[i] * patch[i];
    return dot;
  };
  for (int64_t k = 0; k < n; ++k) {
    const float* first = appearance + k * size;
    if (std::all_of(first, first + size, [](float a) { return a == 0.f; })) continue;  // no first appearance
    const Eigen::Vector3d q(query_xyz[3 * k], query_xyz[3 * k + 1], query_xyz[3 * k + 2]);
    const Eigen::Vector3d x(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
    if ((x - q).squaredNorm() < 1e-12) continue;  // at its query point already
    const Eigen::Vector3d q_in_cam = cam.cam_from_world * q;
    if (!(q_in_cam.z() > 0)) continue;
    const Eigen::Vector2d s = cam.intrinsics.Project(q_in_cam);
    if (!cam.intrinsics.InImage(s.x(), s.y())) continue;
    // The depth test first (one lookup), then the patch (which also keeps s away from the border).
    const cv::Point pixel(std::clamp(static_cast<int>(std::lround(s.x())), 0, depth.cols - 1),
                          std::clamp(static_cast<int>(std::lround(s.y())), 0, depth.rows - 1));
    const float seen = depth.at<float>(pixel);
    if (!(std::isfinite(seen) && std::abs(seen - q_in_cam.z()) <= options_.refind_tolerance * q_in_cam.z())) continue;
    if (!Patch(grey, s, patch.data())) continue;
    const double at_query = ncc(first);
    if (at_query < options_.refind_min_ncc) continue;
    double at_current = -1;
    const Eigen::Vector3d x_in_cam = cam.cam_from_world * x;
    if (x_in_cam.z() > 0 && Patch(grey, cam.intrinsics.Project(x_in_cam), patch.data())) at_current = ncc(first);
    if (at_query >= at_current + options_.refind_margin) refound[k] = 1;
  }
}

bool FlowCue::StoreHoldsOurFlows() {
  if (!store_) return false;
  const std::tuple<DisPreset, double, int, int> ours{options_.dis_preset,
                                                     options_.small_frame_upscale,
                                                     options_.small_frame_variational_iterations,
                                                     options_.dis_gradient_iterations};
  if (!store_->flows_preset) store_->flows_preset = ours;
  return *store_->flows_preset == ours;
}

const cv::Mat& FlowCue::Flow(int from, int to) {
  const std::pair<int, int> key{from, to};
  for (const auto& [pair, flow] : flows_) {
    if (pair == key) return flow;
  }
  const bool stored = StoreHoldsOurFlows();
  if (stored) {
    auto kept = store_->flows.find(key);
    if (kept != store_->flows.end()) {
      if (flows_.size() >= kKeep) flows_.erase(flows_.begin());
      flows_.emplace_back(key, kept->second);
      return flows_.back().second;
    }
  }
  const cv::Ptr<cv::DISOpticalFlow> dis = MakeDisFlow(
      options_.dis_preset, options_.small_frame_variational_iterations, options_.dis_gradient_iterations);
  const cv::Mat grey_from = Images(from).grey;  // shares the pixels; Images may evict
  const cv::Mat grey_to = Images(to).grey;
  cv::Mat flow = DisFlow(*dis, grey_from, grey_to, options_.small_frame_upscale);
  ++flows_computed_;
  const size_t bytes = flow.total() * flow.elemSize();
  if (stored && store_->bytes + bytes <= store_->max_bytes) {
    store_->flows.emplace(key, flow);
    store_->bytes += bytes;
  }
  if (flows_.size() >= kKeep) flows_.erase(flows_.begin());
  flows_.emplace_back(key, std::move(flow));
  return flows_.back().second;
}

void FlowCue::Propose(int from, int to, const float* xyz, int64_t n, float* out_xyz, CueKind* kind) {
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
  const Rigid3 world_from_from = cam_from.cam_from_world.Inverse();
  // Pixel (u, v) of `from`, at camera depth z there, moved by flow f to `to` (steps 3.-4.): false
  // where the flow leaves the image, fails the check back or finds no depth.
  auto move_pixel = [&](float u, float v, cv::Point2f f, double z, Eigen::Vector3d* moved) {
    const float u1 = u + f.x, v1 = v + f.y;
    if (!cam_to.intrinsics.InImage(u1, v1)) return false;
    const cv::Point2f b = SampleFlowBilinear(backward, u1, v1);
    if (std::hypot(f.x + b.x, f.y + b.y) > options_.max_fb_error_px) return false;
    const DepthSample z1 = SampleDepth(view_to, u1, v1, edge, static_cast<float>(z));
    if (!z1.z) return false;
    *moved = world_from_to * cam_to.intrinsics.Unproject(u1, v1, *z1.z);
    return true;
  };
  // The pixel of a depth map nearest to p (clamped to the image) and its depth.
  auto nearest = [](const cv::Mat& depth, const Eigen::Vector2d& p) {
    const cv::Point q(std::clamp(static_cast<int>(std::lround(p.x())), 0, depth.cols - 1),
                      std::clamp(static_cast<int>(std::lround(p.y())), 0, depth.rows - 1));
    return std::make_pair(q, depth.at<float>(q));
  };
  const double radius = options_.neighbour_radius_m;
  const double focal = std::sqrt(cam_from.intrinsics.fx * cam_from.intrinsics.fy);
  std::vector<double> mx, my, mz;
  auto median = [](std::vector<double>& values) {
    const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
    std::nth_element(values.begin(), mid, values.end());
    return *mid;
  };
  // The visible surface within `r` of x at `from` (a window of the projected radius, about 13 x 13
  // samples; where `flow` is given, only the pixels whose flow lies within rigid_flow_px of it),
  // each pixel moved as in 3.-4.: src (world, at `from`) and dst (world, at `to`).
  std::vector<Eigen::Vector3d> src, dst;
  auto moved_surface = [&](int px, int py, const Eigen::Vector3d& x_in_cam, double r, const cv::Point2f* flow) {
    const int half = std::clamp(static_cast<int>(std::ceil(focal * r / x_in_cam.z())), 1, 48);
    const int stride = std::max(1, half / 6);
    src.clear();
    dst.clear();
    Eigen::Vector3d landed;
    for (int qy = std::max(0, py - half); qy <= std::min(depth_from.rows - 1, py + half); qy += stride) {
      for (int qx = std::max(0, px - half); qx <= std::min(depth_from.cols - 1, px + half); qx += stride) {
        const float d = depth_from.at<float>(qy, qx);
        if (!(std::isfinite(d) && d > 0)) continue;
        const Eigen::Vector3d q_in_cam = cam_from.intrinsics.Unproject(qx, qy, d);
        if ((q_in_cam - x_in_cam).squaredNorm() > r * r) continue;
        const cv::Point2f fq = forward.at<cv::Point2f>(qy, qx);
        if (flow != nullptr && std::hypot(fq.x - flow->x, fq.y - flow->y) > options_.rigid_flow_px) continue;
        if (!move_pixel(static_cast<float>(qx), static_cast<float>(qy), fq, d, &landed)) continue;
        src.push_back(world_from_from * q_in_cam);
        dst.push_back(landed);
      }
    }
  };
  // 11.: the rigid motion (rotation and translation) taking src to dst, fitted again without the
  // pixels whose residual exceeds 2.5 times the median (and 5 mm), applied to x into *out. False
  // where fewer than rigid_min_samples pixels take part.
  std::vector<double> residuals;
  auto rigid_move = [&](const Eigen::Vector3d& x, Eigen::Vector3d* out) {
    auto fit = [&](const std::vector<int>* use) {
      const size_t m = use ? use->size() : src.size();
      Eigen::Matrix3Xd a(3, m), b(3, m);
      for (size_t j = 0; j < m; ++j) {
        a.col(static_cast<Eigen::Index>(j)) = src[use ? (*use)[j] : j];
        b.col(static_cast<Eigen::Index>(j)) = dst[use ? (*use)[j] : j];
      }
      return Eigen::Matrix4d(Eigen::umeyama(a, b, false));
    };
    const auto min_samples = static_cast<size_t>(options_.rigid_min_samples);
    if (src.size() < min_samples) return false;
    Eigen::Matrix4d motion = fit(nullptr);
    residuals.resize(src.size());
    for (size_t j = 0; j < src.size(); ++j) {
      residuals[j] = (motion.topLeftCorner<3, 3>() * src[j] + motion.topRightCorner<3, 1>() - dst[j]).norm();
    }
    std::vector<double> sorted = residuals;
    const double cut = std::max(2.5 * median(sorted), 0.005);
    std::vector<int> kept;
    for (size_t j = 0; j < src.size(); ++j) {
      if (residuals[j] <= cut) kept.push_back(static_cast<int>(j));
    }
    if (kept.size() < min_samples) return false;
    motion = fit(&kept);
    *out = motion.topLeftCorner<3, 3>() * x + motion.topRightCorner<3, 1>();
    return true;
  };
  const bool rigid = options_.rigid_radius_m > 0;
  for (int64_t k = 0; k < n; ++k) {
    kind[k] = CueKind::kUnseen;
    const Eigen::Vector3d x = Eigen::Vector3d(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
    const Eigen::Vector3d x_in_cam = cam_from.cam_from_world * x;
    if (!(x_in_cam.z() > 0)) continue;
    const Eigen::Vector2d p = cam_from.intrinsics.Project(x_in_cam);
    if (!cam_from.intrinsics.InImage(p.x(), p.y())) continue;
    const auto [pixel, seen] = nearest(depth_from, p);
    const int px = pixel.x, py = pixel.y;
    const bool seen_valid = std::isfinite(seen) && seen > 0;
    if (seen_valid && seen < x_in_cam.z() - options_.visible_tolerance * x_in_cam.z()) continue;  // behind a surface
    kind[k] = CueKind::kNone;
    Eigen::Vector3d moved;
    const auto u = static_cast<float>(p.x()), v = static_cast<float>(p.y());
    const cv::Point2f f = SampleFlowBilinear(forward, u, v);
    if (seen_valid && std::abs(seen - x_in_cam.z()) <= options_.visible_tolerance * x_in_cam.z() &&
        move_pixel(u, v, f, x_in_cam.z(), &moved)) {
      const Eigen::Vector3d x_in_to = cam_to.cam_from_world * x;
      Eigen::Vector3d fitted;
      bool have_fit = false;
      auto fit = [&] {  // 11., once 9. has kept the proposal (a query unseen there needs no fit)
        if (!rigid) return;
        moved_surface(px, py, x_in_cam, options_.rigid_radius_m, &f);
        have_fit = rigid_move(x, &fitted);
      };
      if (x_in_to.z() > 0) {
        // Where x would be at `to` were it still (steps 5., 8. and 9.), and the depth map there.
        const Eigen::Vector2d still = cam_to.intrinsics.Project(x_in_to);
        const double residual = std::hypot(u + f.x - still.x(), v + f.y - still.y());
        const float there = cam_to.intrinsics.InImage(still.x(), still.y()) ? nearest(depth_to, still).second : 0.f;
        const bool there_valid = std::isfinite(there) && there > 0;
        const double z_to = x_in_to.z();
        if (residual < options_.hidden_still_px && there_valid && there < z_to - options_.visible_tolerance * z_to) {
          const double landing_z = (cam_to.cam_from_world * moved).z();
          if (std::abs(landing_z - there) > options_.visible_tolerance * there) {
            kind[k] = CueKind::kUnseen;  // 9.: the flow was dragged by what hides x
            continue;
          }
        }
        fit();
        // 11.: still only where the fitted motion puts x within the thresholds too.
        double still_residual = residual;
        if (have_fit) {
          const Eigen::Vector3d fitted_in_to = cam_to.cam_from_world * fitted;
          if (fitted_in_to.z() > 0) {
            still_residual = std::max(residual, (cam_to.intrinsics.Project(fitted_in_to) - still).norm());
          }
        }
        const bool is_still = still_residual < options_.static_snap_px ||
                              (still_residual < options_.seen_still_px && there_valid &&
                               std::abs(there - z_to) <= options_.seen_still_tolerance * z_to);  // 5. and 8.
        if (is_still) {
          for (int c = 0; c < 3; ++c) out_xyz[3 * k + c] = xyz[3 * k + c];
          kind[k] = CueKind::kStill;
          continue;
        }
      } else {
        fit();
      }
      if (have_fit) moved = fitted;
      for (int c = 0; c < 3; ++c) out_xyz[3 * k + c] = static_cast<float>(moved[c]);
      kind[k] = CueKind::kFlow;
      continue;
    }
    if (!(radius > 0)) continue;
    moved_surface(px, py, x_in_cam, radius, nullptr);
    Eigen::Vector3d fitted;
    if (rigid && rigid_move(x, &fitted)) {  // 11. in place of the median, where it has enough pixels
      for (int c = 0; c < 3; ++c) out_xyz[3 * k + c] = static_cast<float>(fitted[c]);
      kind[k] = CueKind::kNeighbours;
      continue;
    }
    mx.clear();
    my.clear();
    mz.clear();
    for (size_t j = 0; j < src.size(); ++j) {
      const Eigen::Vector3d motion = dst[j] - src[j];
      mx.push_back(motion.x());
      my.push_back(motion.y());
      mz.push_back(motion.z());
    }
    if (static_cast<int>(mx.size()) < options_.neighbour_min_samples) continue;
    const Eigen::Vector3d motion(median(mx), median(my), median(mz));
    for (int c = 0; c < 3; ++c) out_xyz[3 * k + c] = static_cast<float>(x[c] + motion[c]);
    kind[k] = CueKind::kNeighbours;
  }
}

}  // namespace lt3d::tracker
