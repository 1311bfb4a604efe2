// Synthetic scene generation speed: GenerateSequence (scene, cameras, GT tracks with their
// occlusion ray casts) plus rendering every frame (RGB, depth, mask, normals) on 2 threads, the
// median and best of several runs. The target for the default kubric scene (24 frames, 256x256)
// is under 1 s. Usage: lt3d_bench_synth [spec = kubric:0] [repeats = 5] [threads = 2]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parallel.h"
#include "synth/options.h"
#include "synth/synth.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "kubric:0";
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  const int threads = lt3d::SetNumThreads(argc > 3 ? std::atoi(argv[3]) : 2);
  try {
    const lt3d::synth::SynthOptions options = lt3d::synth::OptionsForSpec(spec);
    std::vector<double> generate_s, render_s, total_s;
    long checksum = 0;  // keeps the renders observable
    for (int r = 0; r < repeats; ++r) {
      const auto start = std::chrono::steady_clock::now();
      const lt3d::Sequence seq = lt3d::synth::GenerateSequence(options);
      const double generated = Seconds(start);
      for (int t = 0; t < seq.NumFrames(); ++t) checksum += seq.Frame(t).rgb.at<cv::Vec3b>(0, 0)[0];
      const double total = Seconds(start);
      generate_s.push_back(generated);
      render_s.push_back(total - generated);
      total_s.push_back(total);
    }
    const double pixels = static_cast<double>(options.width) * options.height * options.num_frames;
    std::printf("synth %s: %d frames %dx%d, %d tracks, %d threads, %d runs\n",
                spec.c_str(),
                options.num_frames,
                options.width,
                options.height,
                options.num_tracks,
                threads,
                repeats);
    std::printf("  generate (scene + GT tracks): median %.3f s\n", Median(generate_s));
    std::printf("  render all frames:            median %.3f s (%.2f Mpixel/s)\n",
                Median(render_s),
                pixels / Median(render_s) * 1e-6);
    std::printf("  total:                        median %.3f s, best %.3f s   [checksum %ld]\n",
                Median(total_s),
                *std::min_element(total_s.begin(), total_s.end()),
                checksum);
  } catch (const lt3d::Error& e) {
    std::fprintf(stderr, "lt3d_bench_synth: %s\n", e.what());
    return 1;
  }
  return 0;
}
