// RunTranslationProbe (tracker.h): the stage-1 network fitted to clouds moved by a known vector.
#include <chrono>
#include <random>

#include "core/error.h"
#include "core/parallel.h"
#include "synth/options.h"
#include "synth/seeds.h"
#include "synth/synth.h"
#include "tracker/internal.h"

namespace lt3d::tracker {

TranslationProbeResult RunTranslationProbe(const TranslationProbeOptions& options) {
  LT3D_CHECK_INPUT(options.steps >= 1 && options.scenes >= 1 && options.radius_m > 0 && options.log_every >= 1,
                   InvalidArgument, "translation probe: steps, scenes, log_every >= 1 and radius > 0 expected");
  SetUpCpuThread(NumThreads());
  torch::manual_seed(options.seed);
  const TrackerConfig config = TrackerConfig::Preset("cpu");
  std::vector<torch::Tensor> xyz, rgb;
  for (int s = 0; s < options.scenes; ++s) {
    synth::SynthOptions synth_options = synth::ParsePreset("kubric");
    synth_options.seed = synth::kTrainSeedBase + s;
    synth_options.width = config.train_width;
    synth_options.height = config.train_height;
    const Sequence seq = synth::GenerateSequence(synth_options);
    for (int t = 0; t < seq.NumFrames(); t += 8) {
      const FrameCloud cloud = MakeFrameCloud(seq.Frame(t), seq.cameras[t], config.num_points, 7 + t);  // world frame
      xyz.push_back(ToTensor(cloud.xyz));
      rgb.push_back(ToTensor(cloud.rgb));
    }
  }
  TrackerNet net(config);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(config.lr).weight_decay(config.weight_decay));
  std::mt19937_64 rng(options.seed + 1);
  std::normal_distribution<float> normal(0, 1);
  TranslationProbeResult result;
  double window_error = 0, window_static = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int step = 1; step <= options.steps; ++step) {
    const size_t frame = std::uniform_int_distribution<size_t>(0, xyz.size() - 1)(rng);
    const torch::Tensor& p0 = xyz[frame];
    const torch::Tensor& c0 = rgb[frame];
    const int64_t n = p0.size(0);
    torch::Tensor d = torch::tensor({normal(rng), normal(rng), normal(rng)});
    d = d / d.norm() * options.radius_m * std::uniform_real_distribution<double>(0.2, 1.0)(rng);
    torch::Tensor moved = torch::ones({n, 1});
    if (options.object) {
      const int64_t centre = std::uniform_int_distribution<int64_t>(0, n - 1)(rng);
      moved = ((p0 - p0[centre]).norm(2, 1) < 1.0).to(torch::kFloat).unsqueeze(1);
    }
    const torch::Tensor flow = moved * d.view({1, 3});
    FramePyramid f0 = net->Encode(p0, c0), f1 = net->Encode(p0 + flow, c0);
    std::vector<int64_t> moving, ids;
    const auto moved_flags = moved.accessor<float, 2>();
    for (int64_t i = 0; i < n; ++i) {
      if (moved_flags[i][0] > 0) moving.push_back(i);
    }
    for (int i = 0; i < 256; ++i) {
      ids.push_back(i < 128 && !moving.empty() ? moving[std::uniform_int_distribution<size_t>(0, moving.size() - 1)(rng)]
                                               : std::uniform_int_distribution<int64_t>(0, n - 1)(rng));
    }
    const torch::Tensor idx = torch::tensor(ids);
    const torch::Tensor target = flow.index_select(0, idx);
    const StepOutput out = net->Step(f0, f1, net->NewState(p0.index_select(0, idx)), false, nullptr);
    torch::Tensor loss = torch::zeros({});
    for (int l = 0; l < config.NumLevels(); ++l) {
      loss = loss + std::pow(config.level_gamma, l) * (out.motion[l] - target).abs().sum(1).mean();
    }
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    window_error += (out.motion[0] - target).abs().sum(1).mean().item<double>();
    window_static += target.abs().sum(1).mean().item<double>();
    if (step % options.log_every == 0 || step == options.steps) {
      const int in_window = (step - 1) % options.log_every + 1;
      result.step.push_back(step);
      result.error_m.push_back(window_error / in_window);
      result.static_error_m.push_back(window_static / in_window);
      window_error = window_static = 0;
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace lt3d::tracker
