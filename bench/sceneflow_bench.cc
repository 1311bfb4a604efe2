// NSFP and FastNSF (baselines/nsfp.h, baselines/fastnsf.h) on the synthetic `flyingthings` preset:
// EPE3D / Acc3DS / Acc3DR / Outliers3D (metrics/sceneflow.h, over the valid pc1 points of each
// pair, averaged over pairs), the wall time per pair, the mean Adam steps and how many fits
// stopped early (converged: `patience` steps without a min_delta improvement of the loss), next
// to the zero-flow baseline. Scenes come from the test seed range (reports/suite.h), 8 pairs (default) of
// 8192 points each. Each estimator runs with its own defaults (DefaultNeuralFlowOptions), but for
// the arguments given. Usage:
// lt3d_bench_sceneflow [num_pairs=8] [max_iterations=0] [patience=0] [threads=0]
// [estimators=fastnsf,nsfp] (0 = the estimator's default; pairs taken in order from scenes
// kTestSeedBase, kTestSeedBase + 1, ...).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "baselines/neural_flow.h"
#include "core/parallel.h"
#include "metrics/sceneflow.h"
#include "reports/suite.h"
#include "synth/options.h"
#include "synth/synth.h"

namespace {

// The metrics of `flow` over the valid points of `pair`.
lt3d::metrics::SceneFlowResult Score(const lt3d::SceneFlowPair& pair,
                                     const lt3d::PointMatrix& flow) {
  std::vector<float> pc1, gt, pred;
  for (Eigen::Index i = 0; i < pair.pc1.rows(); ++i) {
    if (!pair.valid.empty() && !pair.valid[i]) continue;
    for (int k = 0; k < 3; ++k) {
      pc1.push_back(pair.pc1(i, k));
      gt.push_back(pair.flow(i, k));
      pred.push_back(flow(i, k));
    }
  }
  lt3d::metrics::SceneFlowInput<float> input;
  input.num_points = static_cast<int>(pc1.size() / 3);
  input.pc1 = pc1.data();
  input.flow_gt = gt.data();
  input.flow_pred = pred.data();
  return lt3d::metrics::ComputeSceneFlow(input, lt3d::metrics::SceneFlowOptions{});
}

void Report(const std::string& name,
            const std::vector<lt3d::metrics::SceneFlowResult>& results,
            double seconds,
            double mean_iterations,
            int stopped_early) {
  double epe = 0, acc_s = 0, acc_r = 0, outliers = 0;
  for (const auto& r : results) {
    epe += r.epe3d;
    acc_s += r.acc3d_strict;
    acc_r += r.acc3d_relax;
    outliers += r.outliers3d;
  }
  const double n = static_cast<double>(results.size());
  std::printf(
      "%-8s  EPE3D %.4f m  Acc3DS %.3f  Acc3DR %.3f  Outliers3D %.3f  %7.2f s/pair  %6.0f it  "
      "%d/%zu stopped early\n",
      name.c_str(),
      epe / n,
      acc_s / n,
      acc_r / n,
      outliers / n,
      seconds / n,
      mean_iterations,
      stopped_early,
      results.size());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const int num_pairs = argc > 1 ? std::atoi(argv[1]) : 8;
  const int max_iterations = argc > 2 ? std::atoi(argv[2]) : 0;
  const int patience = argc > 3 ? std::atoi(argv[3]) : 0;
  lt3d::SetNumThreads(argc > 4 ? std::atoi(argv[4]) : 0);
  const std::string estimators = argc > 5 ? argv[5] : "fastnsf,nsfp";

  std::vector<lt3d::SceneFlowPair> pairs;
  int num_scenes = 0;
  while (static_cast<int>(pairs.size()) < num_pairs) {
    lt3d::synth::SynthOptions synth = lt3d::synth::ParsePreset("flyingthings");
    synth.seed = lt3d::reports::kTestSeedBase + num_scenes++;
    synth.flow_points = 8192;
    for (lt3d::SceneFlowPair& pair : lt3d::synth::GenerateSceneFlowPairs(synth)) {
      if (static_cast<int>(pairs.size()) < num_pairs) pairs.push_back(std::move(pair));
    }
  }
  std::printf(
      "flyingthings test seeds %llu..%llu: %zu pairs, %lld points, %d threads, "
      "max iterations %d, patience %d (0 = the estimator's default)\n",
      static_cast<unsigned long long>(lt3d::reports::kTestSeedBase),
      static_cast<unsigned long long>(lt3d::reports::kTestSeedBase + num_scenes - 1),
      pairs.size(),
      pairs.empty() ? 0LL : static_cast<long long>(pairs[0].pc1.rows()),
      lt3d::NumThreads(),
      max_iterations,
      patience);

  std::vector<lt3d::metrics::SceneFlowResult> zero;
  for (const lt3d::SceneFlowPair& pair : pairs)
    zero.push_back(Score(pair, lt3d::PointMatrix::Zero(pair.pc1.rows(), 3)));
  Report("zero", zero, 0, 0, 0);
  for (const std::string name : {"fastnsf", "nsfp"}) {
    if (("," + estimators + ",").find("," + name + ",") == std::string::npos) continue;
    lt3d::NeuralFlowOptions options = lt3d::DefaultNeuralFlowOptions(name);
    if (max_iterations > 0) options.max_iterations = max_iterations;
    if (patience > 0) options.patience = patience;
    std::printf("%-8s  learning rate %g, at most %d iterations, patience %d, min_delta %g, %dx%d MLP\n",
                name.c_str(),
                options.learning_rate,
                options.max_iterations,
                options.patience,
                options.min_delta,
                options.hidden_layers,
                options.width);
    std::vector<lt3d::NeuralFlowStats> stats;
    const auto start = std::chrono::steady_clock::now();
    const std::vector<lt3d::PointMatrix> flows =
        lt3d::EstimateSceneFlow(name, pairs, options, &stats);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::vector<lt3d::metrics::SceneFlowResult> results;
    double iterations = 0;
    int stopped_early = 0;
    for (size_t i = 0; i < pairs.size(); ++i) {
      results.push_back(Score(pairs[i], flows[i]));
      iterations += stats[i].iterations;
      stopped_early += stats[i].stopped_early ? 1 : 0;
    }
    Report(name, results, seconds, iterations / pairs.size(), stopped_early);
  }
  return 0;
}
