#include "synth/write_tapvid3d.h"

#include <fmt/format.h>

#include "core/error.h"
#include "core/image_io.h"
#include "core/npz.h"

namespace lt3d::synth {
namespace fs = std::filesystem;

std::string TapVid3dWriteOptions::Validate() const {
  if (jpeg_quality < 0 || jpeg_quality > 100) {
    return fmt::format("jpeg_quality must be in 0..100 (got {})", jpeg_quality);
  }
  return "";
}

void WriteTapVid3d(const Sequence& seq, const fs::path& path, const TapVid3dWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "TapVid3dWriteOptions: {}", why);
  const std::string bad = seq.Validate();
  LT3D_CHECK_INPUT(bad.empty(), InvalidArgument, "sequence {}: {}", seq.name, bad);
  LT3D_CHECK_INPUT(seq.gt.has_value(),
                   InvalidArgument,
                   "sequence {}: TAPVid-3D needs GT tracks and it has none",
                   seq.name);
  const TrackSet& gt = *seq.gt;
  const size_t T = seq.NumFrames();
  const Intrinsics& intrinsics = seq.cameras[0].intrinsics;
  for (size_t t = 1; t < T; ++t) {
    const Intrinsics& other = seq.cameras[t].intrinsics;
    LT3D_CHECK_INPUT(other.fx == intrinsics.fx && other.fy == intrinsics.fy &&
                         other.cx == intrinsics.cx && other.cy == intrinsics.cy,
                     InvalidArgument,
                     "sequence {}: frame {} has other intrinsics than frame 0 (TAPVid-3D has one "
                     "camera per video)",
                     seq.name,
                     t);
  }

  std::vector<int> kept;
  for (int i = 0; i < gt.num_tracks; ++i) {
    if (gt.query_frame[i] >= 0) kept.push_back(i);
  }
  const size_t N = kept.size();
  std::vector<double> queries(N * 3), tracks(T * N * 3), extrinsics(T * 16);
  std::vector<uint8_t> visibility(T * N);
  for (size_t j = 0; j < N; ++j) {
    const int i = kept[j];
    queries[3 * j] = gt.query_uv[2 * i];
    queries[3 * j + 1] = gt.query_uv[2 * i + 1];
    queries[3 * j + 2] = gt.query_frame[i];
  }
  for (size_t t = 0; t < T; ++t) {
    const Rigid3& cam_from_world = seq.cameras[t].cam_from_world;
    for (size_t j = 0; j < N; ++j) {
      const int i = kept[j], tt = static_cast<int>(t);
      const Eigen::Vector3d x_in_cam = cam_from_world * gt.Xyz(i, tt).cast<double>();
      for (int k = 0; k < 3; ++k) tracks[3 * (t * N + j) + k] = x_in_cam[k];
      visibility[t * N + j] = gt.Valid(i, tt) && !gt.Occluded(i, tt);
    }
    const Eigen::Matrix4d m = cam_from_world.Matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) extrinsics[16 * t + 4 * r + c] = m(r, c);
    }
  }
  std::vector<std::string> jpegs(T);
  for (size_t t = 0; t < T; ++t) {
    const FrameData frame = seq.Frame(static_cast<int>(t));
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
    jpegs[t] = EncodeJpeg(frame.rgb, options.jpeg_quality);
  }
  const double fx_fy_cx_cy[4] = {intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy};

  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("images_jpeg_bytes", NpyArray::FromBytes(jpegs));
  arrays.emplace_back("queries_xyt", NpyArray::FromDouble({N, 3}, queries.data()));
  arrays.emplace_back("tracks_XYZ", NpyArray::FromDouble({T, N, 3}, tracks.data()));
  arrays.emplace_back("visibility", NpyArray::FromBool({T, N}, visibility.data()));
  arrays.emplace_back("fx_fy_cx_cy", NpyArray::FromDouble({4}, fx_fy_cx_cy));
  if (options.write_extrinsics) {
    arrays.emplace_back("extrinsics_w2c", NpyArray::FromDouble({T, 4, 4}, extrinsics.data()));
  }
  WriteNpz(path, arrays, false);
}

}  // namespace lt3d::synth
