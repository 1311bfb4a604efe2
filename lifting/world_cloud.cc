#include "lifting/world_cloud.h"

#include <ctime>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>

#include <fmt/format.h>
#include <tbb/parallel_pipeline.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/error.h"
#include "core/parallel.h"
#include "core/simd.h"

namespace lt3d {

namespace {

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// isfinite(z) && z > 0 without a branch, so that the row test vectorizes.
bool HasPoint(float z) { return (z > 0.0f) & (z <= std::numeric_limits<float>::max()); }

int CountPoints(const float* __restrict z, int width) {
  int count = 0;
  for (int x = 0; x < width; ++x) count += HasPoint(z[x]);
  return count;
}

// x_in_world = z * (column[x] + row) + t in double, split into its per-frame part (column, 3 per
// pixel of a row) and its per-row part.
struct RowGeometry {
  const double* column = nullptr;
  double row[3] = {0, 0, 0};
  double t[3] = {0, 0, 0};

  // Pixel x's point, rounded to float once.
  void Point(int x, double z, float* xyz) const {
    for (int c = 0; c < 3; ++c) {
      xyz[c] = static_cast<float>(z * (column[3 * x + c] + row[c]) + t[c]);
    }
  }
};

// Copies with streaming stores on x86-64. A cloud is written once and read later by the
// consumer: writing around the caches saves reading each line before writing it, and leaves the
// caches to the decoders (in the pipeline, back-projection costs a quarter less).
void CopyBytes(void* dst, const void* src, size_t bytes) {
  char* d = static_cast<char*>(dst);
  const char* s = static_cast<const char*>(src);
#if defined(__x86_64__)
  const size_t head = std::min(bytes, (16 - reinterpret_cast<uintptr_t>(d) % 16) % 16);
  std::memcpy(d, s, head);
  d += head;
  s += head;
  bytes -= head;
  for (; bytes >= 16; bytes -= 16, d += 16, s += 16) {
    _mm_stream_si128(reinterpret_cast<__m128i*>(d),
                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(s)));
  }
#endif
  std::memcpy(d, s, bytes);
}

#if defined(__x86_64__)
// RowGeometry::Point for pixels [x, x + 4 * groups) of a row into xyz (16-byte aligned), four
// pixels at a time: their 12 outputs are three 4-double vectors (X0 Y0 Z0 X1) (Y1 Z1 X2 Y2)
// (Z2 X3 Y3 Z3), written with streaming stores. The same IEEE operations in the same order (no
// FMA: AVX2 without the FMA extension), so a point has the same bits on either path.
__attribute__((target("avx2"))) __m128 FourOutputs(__m256d z,
                                                   const double* column,
                                                   __m256d row,
                                                   __m256d t) {
  return _mm256_cvtpd_ps(
      _mm256_add_pd(_mm256_mul_pd(z, _mm256_add_pd(_mm256_loadu_pd(column), row)), t));
}

__attribute__((target("avx2"))) void RowPointsAvx2(
    const RowGeometry& g, const float* z, int x, int groups, float* xyz) {
  const __m256d row_a = _mm256_setr_pd(g.row[0], g.row[1], g.row[2], g.row[0]);
  const __m256d row_b = _mm256_setr_pd(g.row[1], g.row[2], g.row[0], g.row[1]);
  const __m256d row_c = _mm256_setr_pd(g.row[2], g.row[0], g.row[1], g.row[2]);
  const __m256d t_a = _mm256_setr_pd(g.t[0], g.t[1], g.t[2], g.t[0]);
  const __m256d t_b = _mm256_setr_pd(g.t[1], g.t[2], g.t[0], g.t[1]);
  const __m256d t_c = _mm256_setr_pd(g.t[2], g.t[0], g.t[1], g.t[2]);
  const double* column = g.column + 3 * x;
  z += x;
  for (int k = 0; k < groups; ++k, z += 4, column += 12, xyz += 12) {
    const __m256d z4 = _mm256_cvtps_pd(_mm_loadu_ps(z));
    // (z0 z0 z0 z1) (z1 z1 z2 z2) (z2 z3 z3 z3)
    _mm_stream_ps(xyz, FourOutputs(_mm256_permute4x64_pd(z4, 0x40), column, row_a, t_a));
    _mm_stream_ps(xyz + 4, FourOutputs(_mm256_permute4x64_pd(z4, 0xA5), column + 4, row_b, t_b));
    _mm_stream_ps(xyz + 8, FourOutputs(_mm256_permute4x64_pd(z4, 0xFE), column + 8, row_c, t_c));
  }
}

#endif

// The points of a row without holes into xyz, four pixels at a time at the AVX2 level (core/simd.h).
void DenseRowPoints(const RowGeometry& g, const float* z, int width, float* xyz) {
  int x = 0;
#if defined(__x86_64__)
  if (simd::ActiveLevel() >= simd::Level::kAvx2) {
    // One pixel at a time up to a 16-byte boundary of the output, then four at a time.
    for (; x < width && reinterpret_cast<uintptr_t>(xyz + 3 * x) % 16 != 0; ++x) {
      g.Point(x, z[x], xyz + 3 * x);
    }
    if (reinterpret_cast<uintptr_t>(xyz + 3 * x) % 16 == 0) {
      const int groups = (width - x) / 4;
      RowPointsAvx2(g, z, x, groups, xyz + 3 * x);
      x += 4 * groups;
    }
  }
#endif
  for (; x < width; ++x) g.Point(x, z[x], xyz + 3 * x);
}

// A frame on its way through the pipeline: its decoded images, then its cloud.
struct Slot {
  int t = -1;
  FrameData frame;
  WorldCloud cloud;
};

}  // namespace

void BackProjectFrame(const FrameData& frame,
                      const Camera& camera,
                      int frame_index,
                      const BackProjectOptions& options,
                      WorldCloud* cloud) {
  const cv::Mat& depth = frame.depth;
  LT3D_CHECK_INPUT(!depth.empty() && depth.type() == CV_32FC1,
                   InvalidArgument,
                   "frame {}: back-projection needs a CV_32FC1 depth map (got {})",
                   frame_index,
                   depth.empty() ? "none" : fmt::format("OpenCV type {}", depth.type()));
  const bool has_rgb = !frame.rgb.empty();
  LT3D_CHECK_INPUT(!has_rgb || (frame.rgb.type() == CV_8UC3 && frame.rgb.size() == depth.size()),
                   InvalidArgument,
                   "frame {}: rgb must be CV_8UC3 of the depth's size {}x{}",
                   frame_index,
                   depth.cols,
                   depth.rows);
  const bool colour = options.colour && has_rgb;
  const bool index = options.pixel_index;
  const int W = depth.cols, H = depth.rows;
  const size_t pixels = static_cast<size_t>(W) * H;

  // x_in_world = z * R [rx, ry, 1]^T + t = z * (rx R_0 + (ry R_1 + R_2)) + t, with
  // rx = (x - cx) / fx and ry = (y - cy) / fy: the column part is computed once per frame, the
  // row part once per row.
  const Rigid3 world_from_cam = camera.WorldFromCam();
  const Eigen::Matrix3d R = world_from_cam.rotation.toRotationMatrix();
  const Intrinsics& k = camera.intrinsics;
  thread_local std::vector<double> column_part;  // per thread, so reused frame after frame
  column_part.resize(3 * static_cast<size_t>(W));
  for (int x = 0; x < W; ++x) {
    const double rx = (x - k.cx) / k.fx;
    for (int c = 0; c < 3; ++c) column_part[3 * x + c] = rx * R(c, 0);
  }
  RowGeometry g;
  g.column = column_part.data();
  for (int c = 0; c < 3; ++c) g.t[c] = world_from_cam.translation[c];

  // Sized for every pixel, then cut to the points: a reused cloud keeps its buffers, so frame
  // after frame nothing is allocated or cleared.
  cloud->frame = frame_index;
  cloud->xyz_in_world.resize(3 * pixels);
  cloud->rgb.resize(colour ? 3 * pixels : 0);
  cloud->pixel_index.resize(index ? pixels : 0);
  float* xyz = cloud->xyz_in_world.data();
  uint8_t* rgb_out = cloud->rgb.data();
  int32_t* index_out = cloud->pixel_index.data();
  size_t n = 0;
  for (int y = 0; y < H; ++y) {
    const double ry = (y - k.cy) / k.fy;
    for (int c = 0; c < 3; ++c) g.row[c] = ry * R(c, 1) + R(c, 2);
    const float* z = depth.ptr<float>(y);
    const uint8_t* rgb = colour ? frame.rgb.ptr<uint8_t>(y) : nullptr;
    if (CountPoints(z, W) == W) {
      // Rows without holes (every row of the synthetic writer's frames) are written whole.
      DenseRowPoints(g, z, W, xyz + 3 * n);
      if (colour) CopyBytes(rgb_out + 3 * n, rgb, 3 * static_cast<size_t>(W));
      if (index) std::iota(index_out + n, index_out + n + W, y * W);
      n += W;
      continue;
    }
    for (int x = 0; x < W; ++x) {
      if (!HasPoint(z[x])) continue;
      g.Point(x, z[x], xyz + 3 * n);
      if (colour) std::memcpy(rgb_out + 3 * n, rgb + 3 * x, 3);
      if (index) index_out[n] = y * W + x;
      ++n;
    }
  }
#if defined(__x86_64__)
  // Streaming stores are weakly ordered: make them visible before the cloud is handed on.
  _mm_sfence();
#endif
  cloud->xyz_in_world.resize(3 * n);
  cloud->rgb.resize(colour ? 3 * n : 0);
  cloud->pixel_index.resize(index ? n : 0);
}

WorldCloud BackProjectFrame(const FrameData& frame,
                            const Camera& camera,
                            int frame_index,
                            const BackProjectOptions& options) {
  WorldCloud cloud;
  BackProjectFrame(frame, camera, frame_index, options, &cloud);
  return cloud;
}

std::string WorldCloudPipelineOptions::Validate() const {
  if (begin_frame < 0) return fmt::format("begin_frame must be >= 0 (got {})", begin_frame);
  if (end_frame >= 0 && end_frame < begin_frame) {
    return fmt::format("end_frame {} is before begin_frame {}", end_frame, begin_frame);
  }
  if (max_frames_in_flight < 0) {
    return fmt::format("max_frames_in_flight must be >= 0 (got {})", max_frames_in_flight);
  }
  return "";
}

double WorldCloudPipelineResult::FramesPerSecond() const {
  return wall_seconds > 0 ? num_frames / wall_seconds : 0.0;
}

double WorldCloudPipelineResult::LoadShare() const {
  const double total = load_cpu_seconds + backproject_cpu_seconds + consume_cpu_seconds;
  return total > 0 ? load_cpu_seconds / total : 0.0;
}

std::string WorldCloudPipelineResult::Summary() const {
  return fmt::format(
      "{} frames, {} points in {:.3f} s: {:.1f} frames/s; CPU time: load {:.1f} ms/frame "
      "({:.0f}%), "
      "back-projection {:.2f} ms/frame, consumer {:.2f} ms/frame",
      num_frames,
      num_points,
      wall_seconds,
      FramesPerSecond(),
      num_frames > 0 ? 1e3 * load_cpu_seconds / num_frames : 0.0,
      100 * LoadShare(),
      num_frames > 0 ? 1e3 * backproject_cpu_seconds / num_frames : 0.0,
      num_frames > 0 ? 1e3 * consume_cpu_seconds / num_frames : 0.0);
}

WorldCloudPipelineResult RunWorldCloudPipeline(
    const Sequence& seq,
    const WorldCloudPipelineOptions& options,
    const std::function<void(const WorldCloud&)>& consume) {
  const std::string why = options.Validate();
  LT3D_CHECK_INPUT(why.empty(), InvalidArgument, "world cloud pipeline: {}", why);
  const int end = options.end_frame < 0 ? seq.NumFrames() : options.end_frame;
  LT3D_CHECK_INPUT(end <= seq.NumFrames(),
                   InvalidArgument,
                   "world cloud pipeline: end_frame {} is past the {} frames of sequence {}",
                   end,
                   seq.NumFrames(),
                   seq.name);
  const int begin = options.begin_frame;
  const int n = std::max(0, end - begin);
  const size_t tokens = static_cast<size_t>(
      options.max_frames_in_flight > 0 ? options.max_frames_in_flight : 2 * NumThreads());

  // One slot per frame in flight, recycled once its cloud is consumed: after the first frames
  // the clouds' buffers are reused, not allocated (page faults cost as much as back-projection).
  std::vector<Slot> slots(tokens);
  std::vector<Slot*> free_slots;
  for (Slot& slot : slots) free_slots.push_back(&slot);
  std::mutex free_mutex;
  // Per-frame CPU times, each written by the one thread that ran the stage for that frame.
  std::vector<double> load_cpu(n, 0.0), backproject_cpu(n, 0.0);
  double consume_cpu = 0;
  size_t num_points = 0;
  int next = begin;
  const auto start = std::chrono::steady_clock::now();
  tbb::parallel_pipeline(
      tokens,
      tbb::make_filter<void, Slot*>(tbb::filter_mode::serial_in_order,
                                    [&](tbb::flow_control& control) -> Slot* {
                                      if (next >= end) {
                                        control.stop();
                                        return nullptr;
                                      }
                                      // The token limit keeps a slot free for every new frame.
                                      std::lock_guard<std::mutex> lock(free_mutex);
                                      Slot* slot = free_slots.back();
                                      free_slots.pop_back();
                                      slot->t = next++;
                                      return slot;
                                    }) &
          tbb::make_filter<Slot*, Slot*>(tbb::filter_mode::parallel,
                                         [&](Slot* slot) {
                                           const double cpu0 = ThreadCpuSeconds();
                                           // Into the slot's images: decoded in place.
                                           seq.FrameInto(slot->t, &slot->frame);
                                           load_cpu[slot->t - begin] = ThreadCpuSeconds() - cpu0;
                                           return slot;
                                         }) &
          tbb::make_filter<Slot*, Slot*>(
              tbb::filter_mode::parallel,
              [&](Slot* slot) {
                const double cpu0 = ThreadCpuSeconds();
                BackProjectFrame(
                    slot->frame, seq.cameras[slot->t], slot->t, options.cloud, &slot->cloud);
                backproject_cpu[slot->t - begin] = ThreadCpuSeconds() - cpu0;
                return slot;
              }) &
          tbb::make_filter<Slot*, void>(tbb::filter_mode::serial_in_order, [&](Slot* slot) {
            const double cpu0 = ThreadCpuSeconds();
            num_points += slot->cloud.NumPoints();
            consume(slot->cloud);
            consume_cpu += ThreadCpuSeconds() - cpu0;
            std::lock_guard<std::mutex> lock(free_mutex);
            free_slots.push_back(slot);
          }));
  WorldCloudPipelineResult result;
  result.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.num_frames = n;
  result.num_points = num_points;
  result.load_cpu_seconds = std::accumulate(load_cpu.begin(), load_cpu.end(), 0.0);
  result.backproject_cpu_seconds =
      std::accumulate(backproject_cpu.begin(), backproject_cpu.end(), 0.0);
  result.consume_cpu_seconds = consume_cpu;
  return result;
}

}  // namespace lt3d
