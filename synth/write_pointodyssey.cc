#include "synth/write_pointodyssey.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/npz.h"
#include "core/parallel.h"

namespace lt3d::synth {
namespace fs = std::filesystem;

namespace {

// PNG value of a depth in metres: clip(d, 0, 1000) * 65535 / 1000, truncated; no depth -> 0.
uint16_t DepthToPng(float depth_m) {
  if (!std::isfinite(depth_m) || depth_m <= 0) return 0;
  const double clipped = std::min(static_cast<double>(depth_m), 1000.0);
  return static_cast<uint16_t>(clipped * 65535.0 / 1000.0);
}

void CheckFrame(const Sequence& seq, const FrameData& frame, int t) {
  LT3D_CHECK_INPUT(
      frame.rgb.type() == CV_8UC3 && frame.rgb.cols == seq.width && frame.rgb.rows == seq.height,
      InvalidArgument,
      "sequence {}: frame {} rgb is {}x{} type {} (expected {}x{} CV_8UC3)",
      seq.name,
      t,
      frame.rgb.cols,
      frame.rgb.rows,
      frame.rgb.type(),
      seq.width,
      seq.height);
  for (const cv::Mat* image : {&frame.depth, &frame.mask, &frame.normals}) {
    LT3D_CHECK_INPUT(image->empty() || (image->cols == seq.width && image->rows == seq.height),
                     InvalidArgument,
                     "sequence {}: frame {} has a {}x{} map (expected {}x{})",
                     seq.name,
                     t,
                     image->cols,
                     image->rows,
                     seq.width,
                     seq.height);
  }
}

void WriteFrame(const Sequence& seq,
                const FrameData& frame,
                const fs::path& dir,
                int t,
                const PointOdysseyWriteOptions& options) {
  CheckFrame(seq, frame, t);
  const std::string id = fmt::format("{:05d}", t);
  WriteFileAtomic(dir / "rgbs" / ("rgb_" + id + ".jpg"),
                  EncodeJpeg(frame.rgb, options.jpeg_quality));
  if (options.write_depth && !frame.depth.empty()) {
    LT3D_CHECK_INPUT(frame.depth.type() == CV_32FC1,
                     InvalidArgument,
                     "sequence {}: frame {} depth has type {} (expected CV_32FC1)",
                     seq.name,
                     t,
                     frame.depth.type());
    cv::Mat png(frame.depth.rows, frame.depth.cols, CV_16UC1);
    for (int y = 0; y < png.rows; ++y) {
      const float* in = frame.depth.ptr<float>(y);
      uint16_t* out = png.ptr<uint16_t>(y);
      for (int x = 0; x < png.cols; ++x) out[x] = DepthToPng(in[x]);
    }
    WritePng16(dir / "depths" / ("depth_" + id + ".png"), png);
  }
  if (options.write_masks && !frame.mask.empty()) {
    LT3D_CHECK_INPUT(frame.mask.type() == CV_32SC1,
                     InvalidArgument,
                     "sequence {}: frame {} mask has type {} (expected CV_32SC1)",
                     seq.name,
                     t,
                     frame.mask.type());
    double lo = 0, hi = 0;
    cv::minMaxLoc(frame.mask, &lo, &hi);
    LT3D_CHECK_INPUT(lo >= 0 && hi <= 65535,
                     InvalidArgument,
                     "sequence {}: frame {} mask ids span [{}, {}] (expected 0..65535)",
                     seq.name,
                     t,
                     lo,
                     hi);
    cv::Mat png;
    frame.mask.convertTo(png, CV_16U);
    WritePng16(dir / "masks" / ("mask_" + id + ".png"), png);
  }
  if (options.write_normals && !frame.normals.empty()) {
    LT3D_CHECK_INPUT(frame.normals.type() == CV_32FC3,
                     InvalidArgument,
                     "sequence {}: frame {} normals have type {} (expected CV_32FC3)",
                     seq.name,
                     t,
                     frame.normals.type());
    cv::Mat rgb;
    frame.normals.convertTo(rgb, CV_8UC3, 127.5, 127.5);
    WriteFileAtomic(dir / "normals" / ("normal_" + id + ".jpg"),
                    EncodeJpeg(rgb, options.jpeg_quality));
  }
}

NpyArray FloatArray(std::vector<size_t> shape, const std::vector<float>& values, bool float16) {
  return float16 ? NpyArray::FromFloatAsHalf(std::move(shape), values.data())
                 : NpyArray::FromFloat(std::move(shape), values.data());
}

void WriteAnnotations(const Sequence& seq,
                      const fs::path& dir,
                      const PointOdysseyWriteOptions& options) {
  const TrackSet& gt = *seq.gt;
  const size_t S = seq.NumFrames(), N = gt.num_tracks;
  std::vector<float> trajs_2d(S * N * 2), trajs_3d(S * N * 3), intrinsics(S * 9),
      extrinsics(S * 16);
  std::vector<uint8_t> visibs(S * N), valids(S * N);
  for (size_t t = 0; t < S; ++t) {
    for (size_t i = 0; i < N; ++i) {
      const size_t src = gt.Index(static_cast<int>(i), static_cast<int>(t)), dst = t * N + i;
      for (int k = 0; k < 2; ++k) trajs_2d[2 * dst + k] = gt.uv[2 * src + k];
      for (int k = 0; k < 3; ++k) trajs_3d[3 * dst + k] = gt.xyz[3 * src + k];
      valids[dst] = gt.valid[src];
      visibs[dst] = gt.valid[src] && !gt.occluded[src];
    }
    const Eigen::Matrix3d K = seq.cameras[t].intrinsics.Matrix();
    const Eigen::Matrix4d E = seq.cameras[t].cam_from_world.Matrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) intrinsics[9 * t + 3 * r + c] = static_cast<float>(K(r, c));
    }
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) extrinsics[16 * t + 4 * r + c] = static_cast<float>(E(r, c));
    }
  }
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("trajs_2d", FloatArray({S, N, 2}, trajs_2d, options.float16));
  arrays.emplace_back("trajs_3d", FloatArray({S, N, 3}, trajs_3d, options.float16));
  if (options.version_1_0) {
    std::vector<uint8_t> visibilities(S * N);
    for (size_t k = 0; k < S * N; ++k) visibilities[k] = valids[k] ? visibs[k] : 2;
    arrays.emplace_back("visibilities", NpyArray::FromUInt8({S, N}, visibilities.data()));
  } else {
    arrays.emplace_back("visibs", NpyArray::FromBool({S, N}, visibs.data()));
    arrays.emplace_back("valids", NpyArray::FromBool({S, N}, valids.data()));
  }
  arrays.emplace_back("intrinsics", FloatArray({S, 3, 3}, intrinsics, options.float16));
  arrays.emplace_back("extrinsics", FloatArray({S, 4, 4}, extrinsics, options.float16));
  WriteNpz(dir / (options.version_1_0 ? "annotations.npz" : "anno.npz"), arrays, true);
  const int64_t shape[3] = {static_cast<int64_t>(S), static_cast<int64_t>(N), 3};
  WriteNpz(dir / "info.npz", {{"trajs_3d", NpyArray::FromInt64({3}, shape)}}, true);
}

}  // namespace

std::string PointOdysseyWriteOptions::Validate() const {
  if (jpeg_quality < 0 || jpeg_quality > 100) {
    return fmt::format("jpeg_quality must be in 0..100 (got {})", jpeg_quality);
  }
  return "";
}

void WritePointOdyssey(const Sequence& seq,
                       const fs::path& seq_dir,
                       const PointOdysseyWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "PointOdysseyWriteOptions: {}", why);
  const std::string bad = seq.Validate();
  LT3D_CHECK_INPUT(bad.empty(), InvalidArgument, "sequence {}: {}", seq.name, bad);
  LT3D_CHECK_INPUT(seq.gt.has_value(),
                   InvalidArgument,
                   "sequence {}: PointOdyssey needs GT tracks (anno.npz) and it has none",
                   seq.name);

  WriteFolderAtomically(seq_dir, [&](const fs::path& temp) {
    for (const char* sub : {"rgbs", "depths", "masks", "normals"})
      fs::create_directories(temp / sub);
    // Frames are read in order (a video-backed source decodes sequentially) and encoded in
    // parallel, a batch of a few frames per thread at a time.
    const int batch = 4 * NumThreads();
    for (int t0 = 0; t0 < seq.NumFrames(); t0 += batch) {
      const int t1 = std::min(seq.NumFrames(), t0 + batch);
      std::vector<FrameData> frames;
      for (int t = t0; t < t1; ++t) frames.push_back(seq.Frame(t));
      ParallelForRethrow(t1 - t0,
                         [&](int k) { WriteFrame(seq, frames[k], temp, t0 + k, options); });
    }
    for (const char* sub : {"depths", "masks", "normals"}) {
      if (fs::is_empty(temp / sub)) fs::remove(temp / sub);
    }
    WriteAnnotations(seq, temp, options);
  });
}

}  // namespace lt3d::synth
