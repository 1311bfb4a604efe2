#include "synth/write_lsfodyssey.h"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/npz.h"

namespace lt3d::synth {
namespace fs = std::filesystem;

namespace {

void WriteVideo(const Sequence& seq,
                const fs::path& path,
                const LsfOdysseyWriteOptions& options,
                NpyArray* deps) {
  cv::VideoWriter writer;
  std::string tried;
  for (const auto& code : options.fourccs) {
    const int fourcc = cv::VideoWriter::fourcc(code[0], code[1], code[2], code[3]);
    if (writer.open(path.string(), fourcc, options.fps, cv::Size(seq.width, seq.height), true))
      break;
    tried += (tried.empty() ? "" : ", ") + code;
  }
  LT3D_CHECK_INPUT(writer.isOpened(),
                   IoError,
                   "{}: this OpenCV build cannot write an mp4 video with any of the codecs {}",
                   path.string(),
                   tried);
  const size_t pixels = static_cast<size_t>(seq.width) * seq.height;
  for (int t = 0; t < seq.NumFrames(); ++t) {
    const FrameData frame = seq.Frame(t);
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
    cv::Mat bgr;
    cv::cvtColor(frame.rgb, bgr, cv::COLOR_RGB2BGR);
    writer.write(bgr);
    if (frame.depth.empty()) continue;
    LT3D_CHECK_INPUT(frame.depth.type() == CV_32FC1 && frame.depth.cols == seq.width &&
                         frame.depth.rows == seq.height,
                     InvalidArgument,
                     "sequence {}: frame {} depth is {}x{} type {} (expected {}x{} CV_32FC1)",
                     seq.name,
                     t,
                     frame.depth.cols,
                     frame.depth.rows,
                     frame.depth.type(),
                     seq.width,
                     seq.height);
    uint16_t* out = reinterpret_cast<uint16_t*>(deps->data.data()) + t * pixels;
    for (int y = 0; y < seq.height; ++y) {
      const float* in = frame.depth.ptr<float>(y);
      for (int x = 0; x < seq.width; ++x) {
        out[static_cast<size_t>(y) * seq.width + x] =
            FloatToHalf(std::isfinite(in[x]) && in[x] > 0 ? in[x] : 0.f);
      }
    }
  }
  writer.release();
}

void WriteArrays(const Sequence& seq, const fs::path& dir, const NpyArray& deps) {
  const TrackSet& gt = *seq.gt;
  const size_t T = seq.NumFrames(), N = gt.num_tracks;
  std::vector<float> track_g(T * N * 5), intris(T * 9), extris(T * 16);
  for (size_t t = 0; t < T; ++t) {
    const Rigid3& cam_from_world = seq.cameras[t].cam_from_world;
    for (size_t i = 0; i < N; ++i) {
      const int ii = static_cast<int>(i), tt = static_cast<int>(t);
      float* row = &track_g[5 * (t * N + i)];
      const Eigen::Vector3d x_in_cam = cam_from_world * gt.Xyz(ii, tt).cast<double>();
      row[0] = gt.Uv(ii, tt).x();
      row[1] = gt.Uv(ii, tt).y();
      row[2] = static_cast<float>(x_in_cam.z());
      row[3] = gt.Valid(ii, tt) && !gt.Occluded(ii, tt);
      row[4] = gt.Valid(ii, tt);
    }
    const Eigen::Matrix3d K = seq.cameras[t].intrinsics.Matrix();
    const Eigen::Matrix4d E = cam_from_world.Matrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) intris[9 * t + 3 * r + c] = static_cast<float>(K(r, c));
    }
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) extris[16 * t + 4 * r + c] = static_cast<float>(E(r, c));
    }
  }
  WriteNpz(dir / "track.npz", {{"track_g", NpyArray::FromFloat({T, N, 5}, track_g.data())}}, true);
  WriteNpz(dir / "deps.npz", {{"deps", deps}}, true);
  WriteNpz(dir / "intris.npz",
           {{"intris", NpyArray::FromFloat({1, T, 3, 3}, intris.data())},
            {"extris", NpyArray::FromFloat({1, T, 4, 4}, extris.data())}},
           true);
}

}  // namespace

std::string LsfOdysseyWriteOptions::Validate() const {
  if (!(fps > 0 && std::isfinite(fps))) return fmt::format("fps must be positive (got {})", fps);
  if (fourccs.empty()) return "fourccs must name at least one codec";
  for (const auto& code : fourccs) {
    if (code.size() != 4) return fmt::format("fourcc '{}' must have 4 characters", code);
  }
  return "";
}

void WriteLsfOdyssey(const Sequence& seq,
                     const fs::path& dir,
                     const LsfOdysseyWriteOptions& options) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "LsfOdysseyWriteOptions: {}", why);
  const std::string bad = seq.Validate();
  LT3D_CHECK_INPUT(bad.empty(), InvalidArgument, "sequence {}: {}", seq.name, bad);
  LT3D_CHECK_INPUT(seq.gt.has_value(),
                   InvalidArgument,
                   "sequence {}: LSFOdyssey needs GT tracks (track.npz) and it has none",
                   seq.name);

  WriteFolderAtomically(dir, [&](const fs::path& temp) {
    // float16 (T,1,H,W), filled frame by frame; zero bits are +0.0.
    NpyArray deps;
    deps.dtype = DType::kFloat16;
    deps.item_size = 2;
    deps.shape = {static_cast<size_t>(seq.NumFrames()),
                  1,
                  static_cast<size_t>(seq.height),
                  static_cast<size_t>(seq.width)};
    deps.data.assign(deps.NumElements() * 2, 0);
    WriteVideo(seq, temp / "rgb.mp4", options, &deps);
    WriteArrays(seq, temp, deps);
  });
}

}  // namespace lt3d::synth
