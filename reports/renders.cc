#include "reports/renders.h"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image_io.h"
#include "lifting/novel_view.h"
#include "lifting/projection.h"

namespace lt3d::reports {
namespace fs = std::filesystem;

std::string RenderOptions::Validate() const {
  if (max_tracks <= 0) return "max_tracks must be positive";
  if (fps <= 0) return "fps must be positive";
  return "";
}

namespace {

const cv::Scalar kGtColour(60, 200, 60);     // RGB order: the frames are RGB
const cv::Scalar kPredColour(230, 80, 40);

// Draws tracks `ids` from frame 0 to `last` as polylines (a break where a point is not finite).
void DrawTracks(cv::Mat& image, const std::vector<float>& uv, int num_frames, const std::vector<int>& ids, int last,
                const cv::Scalar& colour) {
  for (int i : ids) {
    cv::Point2f prev(NAN, NAN);
    for (int t = 0; t <= last; ++t) {
      const size_t k = 2 * (static_cast<size_t>(i) * num_frames + t);
      const cv::Point2f p(uv[k], uv[k + 1]);
      const bool ok = std::isfinite(p.x) && std::isfinite(p.y) && std::abs(p.x) < 1e5 && std::abs(p.y) < 1e5;
      if (ok && std::isfinite(prev.x)) cv::line(image, prev * 4, p * 4, colour, 1, cv::LINE_AA, 2);
      prev = ok ? p : cv::Point2f(NAN, NAN);
    }
    if (std::isfinite(prev.x)) cv::circle(image, prev * 4, 3 * 4, colour, -1, cv::LINE_AA, 2);
  }
}

std::vector<float> ProjectedUv(const TrackSet& tracks, const std::vector<Camera>& cams) {
  return ProjectTracks(tracks, cams).uv;
}

}  // namespace

std::vector<fs::path> RenderTrajectories(const Sequence& seq, const Prediction& pred, const fs::path& out_dir,
                                         const std::string& stem, const RenderOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "render options: {}", why);
  LT3D_CHECK_INPUT(seq.gt.has_value(), InvalidArgument, "{}: no GT tracks to render against", seq.name);
  const TrackSet& gt = *seq.gt;
  LT3D_CHECK_INPUT(pred.tracks.num_tracks == gt.num_tracks && pred.tracks.num_frames == gt.num_frames,
                   InvalidArgument, "{}: prediction has {}x{} tracks x frames, GT {}x{}", seq.name,
                   pred.tracks.num_tracks, pred.tracks.num_frames, gt.num_tracks, gt.num_frames);
  const int n = std::min(options.max_tracks, gt.num_tracks);
  std::vector<int> ids;
  for (int k = 0; k < n; ++k) ids.push_back(static_cast<int>(static_cast<long>(k) * gt.num_tracks / n));
  const int T = gt.num_frames;

  NovelViewOptions nv;
  nv.angles_deg = {options.rotated_angle_deg};
  const std::vector<Camera> rotated = NovelViewCamerasPerFrame(seq.cameras, nv)[0];
  const std::vector<float> gt_uv = ProjectedUv(gt, seq.cameras);
  const std::vector<float> pred_uv = ProjectedUv(pred.tracks, seq.cameras);
  const std::vector<float> gt_rot = ProjectedUv(gt, rotated);
  const std::vector<float> pred_rot = ProjectedUv(pred.tracks, rotated);

  auto compose = [&](int last, bool with_rotated) {
    cv::Mat frame = seq.Frame(last).rgb.clone();
    cv::Mat original;
    cv::addWeighted(frame, 0.6, cv::Mat(frame.size(), frame.type(), cv::Scalar::all(0)), 0.4, 0, original);
    DrawTracks(original, gt_uv, T, ids, last, kGtColour);
    DrawTracks(original, pred_uv, T, ids, last, kPredColour);
    if (!with_rotated) return original;
    cv::Mat side(frame.size(), frame.type(), cv::Scalar(25, 25, 35));
    DrawTracks(side, gt_rot, T, ids, last, kGtColour);
    DrawTracks(side, pred_rot, T, ids, last, kPredColour);
    cv::Mat both;
    cv::hconcat(original, side, both);
    cv::putText(both, "original view", {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar::all(255), 1, cv::LINE_AA);
    cv::putText(both, fmt::format("rotated {:g} deg about z", options.rotated_angle_deg), {frame.cols + 6, 16},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar::all(255), 1, cv::LINE_AA);
    cv::putText(both, "GT", {6, frame.rows - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kGtColour, 1, cv::LINE_AA);
    cv::putText(both, pred.method, {36, frame.rows - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kPredColour, 1, cv::LINE_AA);
    return both;
  };

  std::vector<fs::path> written;
  const fs::path png = out_dir / (stem + ".png");
  WriteImage8(png, compose(T - 1, true));
  written.push_back(png);
  if (options.write_video) {
    const fs::path mp4 = out_dir / (stem + ".mp4");
    AtomicFile file(mp4);
    // VideoWriter picks the container from the extension, so the temp name must end in .mp4.
    const fs::path temp = file.TempPath().string() + ".mp4";
    {
      cv::Mat first = compose(0, true);
      cv::VideoWriter writer(temp.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), options.fps, first.size());
      LT3D_CHECK_INPUT(writer.isOpened(), IoError, "{}: OpenCV cannot write MP4 ('mp4v') here", mp4.string());
      for (int t = 0; t < T; ++t) {
        cv::Mat bgr;
        cv::cvtColor(compose(t, true), bgr, cv::COLOR_RGB2BGR);
        writer.write(bgr);
      }
    }
    fs::rename(temp, file.TempPath());
    file.Commit();
    written.push_back(mp4);
  }
  return written;
}

}  // namespace lt3d::reports
