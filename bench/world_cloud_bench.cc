// PointOdyssey frame -> world point cloud throughput (lifting/world_cloud.h), on a sequence the
// synthetic PointOdyssey writer wrote into a temporary folder: the odyssey preset at the
// release's 960x540 (JPEG rgb + 16-bit PNG depth per frame; masks and normals not loaded).
//   codec only    cv::imdecode of each frame's JPEG and PNG from memory, serial, thread CPU time:
//                 the per-core codec cost, and the codec-bound rate on T threads, T / that cost
//   naive serial  for each frame: seq.Frame(t), then world_from_cam * Unproject per pixel, the
//                 way a direct port of the numpy code reads (the reference)
//   serial        for each frame: seq.Frame(t), then BackProjectFrame (the pipeline's kernel)
//                 into one reused cloud
//   pipeline      RunWorldCloudPipeline on T threads
// Rates are frames over wall time, the best of R runs each; on a shared machine the cores the
// pipeline got and its rate from CPU time on T free cores are printed too. Printed: frames/s of
// each, the pipeline's share of the codec-bound rate (issue 3 asks for >= 70% on 2 cores), the
// share of the pipeline's CPU time spent loading frames (file read + decode) and in the codecs
// alone, and pipeline / naive serial. Exits 1 when the pipeline and the naive reference disagree.
// Usage: lt3d_bench_world_cloud [frames = 200] [threads = 2] [repeats = 3] [width = 960]
//        [height = 540]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "lifting/world_cloud.h"
#include "loaders/pointodyssey.h"
#include "synth/options.h"
#include "synth/synth.h"
#include "synth/write_pointodyssey.h"

namespace {

namespace fs = std::filesystem;

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double ProcessCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// What a run saw of each frame, to compare the pipeline with the reference: the point count
// and the sum of every 64th point's coordinates.
struct FrameDigest {
  size_t points = 0;
  double sum = 0, abs_sum = 0;

  // Float rounding of each coordinate is within 1e-7 relative.
  bool Agrees(const FrameDigest& other) const {
    return points == other.points && std::abs(sum - other.sum) <= 1e-6 * (1 + abs_sum);
  }
};

FrameDigest Digest(const float* xyz, size_t points) {
  FrameDigest digest;
  digest.points = points;
  for (size_t k = 0; k < 3 * points; k += 3 * 64) {
    for (int c = 0; c < 3; ++c) {
      digest.sum += xyz[k + c];
      digest.abs_sum += std::abs(xyz[k + c]);
    }
  }
  return digest;
}

// Removes the benchmark's data folder however the run ends.
struct TempFolder {
  fs::path path;
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// The reference: every pixel through the camera API, one at a time.
FrameDigest NaiveCloud(const lt3d::FrameData& frame, const lt3d::Camera& cam) {
  std::vector<float> xyz;
  std::vector<uint8_t> rgb;
  for (int y = 0; y < frame.depth.rows; ++y) {
    for (int x = 0; x < frame.depth.cols; ++x) {
      const float z = frame.depth.at<float>(y, x);
      if (!(std::isfinite(z) && z > 0)) continue;
      const Eigen::Vector3d x_in_world = cam.WorldFromCam() * cam.intrinsics.Unproject(x, y, z);
      for (int c = 0; c < 3; ++c) xyz.push_back(static_cast<float>(x_in_world[c]));
      const cv::Vec3b colour = frame.rgb.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) rgb.push_back(colour[c]);
    }
  }
  return Digest(xyz.data(), xyz.size() / 3);
}

template <typename Fn>
double BestWallSeconds(int repeats, Fn&& fn) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    best = std::min(best, Seconds(start));
  }
  return best;
}

int Run(int num_frames, int threads, int repeats, int width, int height) {
  lt3d::synth::SynthOptions options = lt3d::synth::ParsePreset("odyssey");
  options.seed = 2000000;
  options.num_frames = num_frames;
  options.width = width;
  options.height = height;
  options.num_tracks = 64;
  const TempFolder root{fs::temp_directory_path() /
                        fmt::format("lt3d_bench_world_cloud_{}", getpid())};
  const fs::path seq_dir = root.path / "test" / options.SequenceName();
  lt3d::SetNumThreads(0);
  const auto write_start = std::chrono::steady_clock::now();
  lt3d::synth::WritePointOdyssey(lt3d::synth::GenerateSequence(options), seq_dir);
  const double write_seconds = Seconds(write_start);

  lt3d::PointOdysseyOptions load_options;
  load_options.load_masks = false;
  const lt3d::Sequence seq = lt3d::LoadPointOdysseySequence(seq_dir, load_options);
  uintmax_t jpeg_bytes = 0, png_bytes = 0;
  for (int t = 0; t < num_frames; ++t) {
    jpeg_bytes += fs::file_size(seq_dir / "rgbs" / fmt::format("rgb_{:05d}.jpg", t));
    png_bytes += fs::file_size(seq_dir / "depths" / fmt::format("depth_{:05d}.png", t));
  }
  std::printf(
      "world clouds of %s: %d frames %dx%d (JPEG %.0f kB + 16-bit PNG %.0f kB per frame), written "
      "in %.1f s; %d threads, best of %d\n",
      seq.name.c_str(),
      num_frames,
      width,
      height,
      jpeg_bytes / 1e3 / num_frames,
      png_bytes / 1e3 / num_frames,
      write_seconds,
      threads,
      repeats);

  // Codec only: decode each frame's files from memory on this thread.
  double jpeg_cpu = 1e30, png_cpu = 1e30;
  {
    std::vector<std::string> jpegs, pngs;
    for (int t = 0; t < num_frames; ++t) {
      jpegs.push_back(lt3d::ReadFileBytes(seq_dir / "rgbs" / fmt::format("rgb_{:05d}.jpg", t)));
      pngs.push_back(lt3d::ReadFileBytes(seq_dir / "depths" / fmt::format("depth_{:05d}.png", t)));
    }
    auto decode_all = [](const std::vector<std::string>& files, int flags) {
      const double start = ThreadCpuSeconds();
      for (const std::string& bytes : files) {
        const cv::Mat image = cv::imdecode(
            cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
            flags);
        if (image.empty()) throw lt3d::FormatError("bench: a frame did not decode");
      }
      return ThreadCpuSeconds() - start;
    };
    for (int r = 0; r < repeats; ++r) {
      jpeg_cpu = std::min(jpeg_cpu, decode_all(jpegs, cv::IMREAD_COLOR));
      png_cpu = std::min(png_cpu, decode_all(pngs, cv::IMREAD_UNCHANGED));
    }
  }
  const double codec_per_frame = (jpeg_cpu + png_cpu) / num_frames;
  const double codec_bound_fps = threads / codec_per_frame;

  // Naive serial reference and the serial kernel, on one thread.
  lt3d::SetNumThreads(1);
  std::vector<FrameDigest> naive(num_frames);
  const double naive_seconds = BestWallSeconds(repeats, [&] {
    for (int t = 0; t < num_frames; ++t) naive[t] = NaiveCloud(seq.Frame(t), seq.cameras[t]);
  });
  const double serial_seconds = BestWallSeconds(repeats, [&] {
    lt3d::WorldCloud cloud;
    for (int t = 0; t < num_frames; ++t) {
      lt3d::BackProjectFrame(seq.Frame(t), seq.cameras[t], t, {}, &cloud);
      if (cloud.NumPoints() != naive[t].points) throw lt3d::Error("bench: serial kernel differs");
    }
  });

  lt3d::SetNumThreads(threads);
  std::vector<FrameDigest> piped(num_frames);
  lt3d::WorldCloudPipelineResult best;
  double best_cores = 0;  // process CPU time over wall time during the best run
  for (int r = 0; r < repeats; ++r) {
    const double cpu0 = ProcessCpuSeconds();
    const lt3d::WorldCloudPipelineResult result =
        lt3d::RunWorldCloudPipeline(seq, {}, [&](const lt3d::WorldCloud& cloud) {
          piped[cloud.frame] = Digest(cloud.xyz_in_world.data(), cloud.NumPoints());
        });
    if (r == 0 || result.wall_seconds < best.wall_seconds) {
      best = result;
      best_cores = (ProcessCpuSeconds() - cpu0) / result.wall_seconds;
    }
  }

  size_t mismatches = 0;
  for (int t = 0; t < num_frames; ++t) {
    mismatches += piped[t].Agrees(naive[t]) ? 0 : 1;
  }

  const double pipeline_fps = best.FramesPerSecond();
  const double pipeline_cpu =
      best.load_cpu_seconds + best.backproject_cpu_seconds + best.consume_cpu_seconds;
  std::printf("%-34s %9s %10s\n", "", "frames/s", "ms/frame");
  auto row = [](const char* name, double fps) {
    std::printf("%-34s %9.1f %10.2f\n", name, fps, 1e3 / fps);
  };
  row("codec only, 1 core (JPEG + PNG)", 1 / codec_per_frame);
  std::printf("  JPEG %.2f ms + PNG %.2f ms per frame per core\n",
              1e3 * jpeg_cpu / num_frames,
              1e3 * png_cpu / num_frames);
  row(fmt::format("codec-bound rate, {} threads", threads).c_str(), codec_bound_fps);
  row("naive serial reference, 1 thread", num_frames / naive_seconds);
  row("serial BackProjectFrame, 1 thread", num_frames / serial_seconds);
  row(fmt::format("pipeline, {} threads", threads).c_str(), pipeline_fps);
  std::printf("pipeline: %s\n", best.Summary().c_str());
  // On a shared machine the threads do not get whole cores: say how much they got, and what the
  // pipeline's CPU cost per frame gives on T free cores.
  double load[1] = {0};
  getloadavg(load, 1);
  std::printf(
      "pipeline ran on %.2f cores on average (load average %.1f on %u cores); its CPU cost "
      "(%.2f ms/frame) gives %.1f frames/s on %d free cores\n",
      best_cores,
      load[0],
      std::thread::hardware_concurrency(),
      1e3 * pipeline_cpu / num_frames,
      threads * num_frames / pipeline_cpu,
      threads);
  std::printf("pipeline / codec-bound rate: %.0f%% (target >= 70%%)\n",
              100 * pipeline_fps / codec_bound_fps);
  std::printf(
      "pipeline CPU time in loading frames (read + decode + conversion): %.0f%%; in the "
      "codecs alone: %.0f%%\n",
      100 * best.LoadShare(),
      100 * codec_per_frame * num_frames / pipeline_cpu);
  std::printf("pipeline / naive serial: %.2fx; pipeline / serial kernel: %.2fx\n",
              pipeline_fps * naive_seconds / num_frames,
              pipeline_fps * serial_seconds / num_frames);
  std::printf("pipeline vs naive reference: %zu of %d frames differ\n", mismatches, num_frames);
  return mismatches == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 200;
  const int threads = argc > 2 ? std::max(1, std::atoi(argv[2])) : 2;
  const int repeats = argc > 3 ? std::max(1, std::atoi(argv[3])) : 3;
  const int width = argc > 4 ? std::atoi(argv[4]) : 960;
  const int height = argc > 5 ? std::atoi(argv[5]) : 540;
  try {
    return Run(frames, threads, repeats, width, height);
  } catch (const lt3d::Error& e) {
    std::fprintf(stderr, "lt3d_bench_world_cloud: %s\n", e.what());
    return 1;
  }
}
