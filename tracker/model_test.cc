// Tests of the tracker network: deterministic geometry against brute-force references, output
// shapes, gradient flow to every parameter group, permutation invariance of the point input,
// selective vs full decoding.
#include <dlfcn.h>

#include <algorithm>
#include <limits>
#include <string>
#include <map>
#include <numeric>

// LibTorch first: c10 defines its own CHECK (an abort, not a Catch assertion), and Catch's must win.
#include <torch/torch.h>
#include <catch2/catch.hpp>

#include "core/parallel.h"
#include "tracker/config.h"
#include "tracker/model.h"
#include "tracker/test_nets.h"

namespace lt3d::tracker {
namespace {

using test::Cloud;
using test::SmallConfig;

// Runs three frames: a step from frame 0 and a second step with memory.
std::vector<torch::Tensor> RunQueries(TrackerNet& net, const std::vector<torch::Tensor>& clouds,
                                      const std::vector<torch::Tensor>& colours,
                                      const torch::Tensor& queries, bool fusion) {
  std::vector<FramePyramid> frames;
  for (size_t t = 0; t < clouds.size(); ++t) frames.push_back(net->Encode(clouds[t], colours[t]));
  QueryState state = net->NewState(queries), next;
  std::vector<torch::Tensor> outputs;
  for (size_t t = 0; t + 1 < clouds.size(); ++t) {
    StepOutput out = net->Step(frames[t], frames[t + 1], state, fusion, &next);
    for (size_t l = 0; l < out.motion.size(); ++l) {
      outputs.push_back(out.motion[l]);
      outputs.push_back(out.occlusion[l]);
    }
    if (out.moving.defined()) outputs.push_back(out.moving);  // the static gate (fusion only)
    state = next;
  }
  return outputs;
}

}  // namespace

TEST_CASE("knn_matches_brute_force_reference", "[tracker]") {
  const torch::Tensor ref = Cloud(500, 1), query = Cloud(70, 2);
  const torch::Tensor knn = Knn(query, ref, 10);
  REQUIRE(knn.sizes() == torch::IntArrayRef({70, 10}));
  auto r = ref.accessor<float, 2>();
  auto q = query.accessor<float, 2>();
  auto kn = knn.accessor<int64_t, 2>();
  for (int i = 0; i < 70; ++i) {
    std::vector<std::pair<float, int64_t>> all;
    for (int j = 0; j < 500; ++j) {
      const float dx = r[j][0] - q[i][0], dy = r[j][1] - q[i][1], dz = r[j][2] - q[i][2];
      all.push_back({dx * dx + dy * dy + dz * dz, j});
    }
    std::sort(all.begin(), all.end());
    for (int s = 0; s < 10; ++s) REQUIRE(kn[i][s] == all[s].second);
  }
  // Duplicated points: ties resolve to the lower index; fewer points than k repeat the nearest.
  const torch::Tensor dup = torch::cat({ref.slice(0, 0, 3), ref.slice(0, 0, 3)});
  const torch::Tensor small = Knn(ref.slice(0, 0, 1), dup, 8);
  REQUIRE(small[0][0].item<int64_t>() == 0);
  REQUIRE(small[0][1].item<int64_t>() == 3);
  REQUIRE(small[0][7].item<int64_t>() == 0);
}

// The grid search must pick exactly the brute force's neighbours (same float distances, ties to
// the lower index) on clouds that stress it: a surface (most cells empty), clusters, points 100 m
// from the origin, a lattice (many equal distances), queries far outside the cloud, fewer points
// than k, a non-finite query; on 1 and 2 threads. A wrong stopping bound or shell walk shows up as
// a different index in some row.
TEST_CASE("grid_knn_equals_brute_force_on_hard_clouds", "[tracker]") {
  torch::manual_seed(11);
  std::vector<std::pair<std::string, torch::Tensor>> clouds;
  torch::Tensor plane = torch::rand({3000, 3}) * 4 - 2;
  plane.select(1, 2).mul_(0.001);
  clouds.push_back({"surface", plane});
  clouds.push_back({"clusters", torch::cat({torch::randn({1500, 3}) * 0.05, torch::randn({1500, 3}) * 0.05 + 3})});
  clouds.push_back({"far", torch::rand({2500, 3}) + 100});
  clouds.push_back({"lattice", torch::randint(0, 12, {2000, 3}).to(torch::kFloat) * 0.1f});
  clouds.push_back({"line", torch::cat({torch::rand({2000, 1}) * 10, torch::zeros({2000, 2})}, 1)});
  const int saved = torch::get_num_threads();
  for (const auto& [name, ref] : clouds) {
    const torch::Tensor lo = std::get<0>(ref.min(0)), hi = std::get<0>(ref.max(0));
    // Queries inside, around and far outside the cloud's box, and on its points (exact ties).
    torch::Tensor query = torch::cat({lo + (hi - lo) * (torch::rand({300, 3}) * 1.4 - 0.2), ref.slice(0, 0, 50),
                                      lo + (hi - lo) * 30 * torch::randn({20, 3})});
    for (int k : {1, 8, 16}) {
      const torch::Tensor expected = KnnBruteForce(query, ref, k);
      for (int threads : {1, 2}) {
        torch::set_num_threads(threads);
        INFO(name << " k " << k << " threads " << threads);
        CHECK(torch::equal(Knn(query, ref, k), expected));
      }
    }
  }
  torch::set_num_threads(saved);
  // A NaN query (no grid cell) and a reference cloud with a NaN point fall back to brute force.
  torch::Tensor ref = clouds[0].second.clone(), query = ref.slice(0, 0, 40).clone();
  query[3][1] = std::numeric_limits<float>::quiet_NaN();
  CHECK(torch::equal(Knn(query, ref, 8), KnnBruteForce(query, ref, 8)));
  ref[7][0] = std::numeric_limits<float>::quiet_NaN();
  CHECK(torch::equal(Knn(query, ref, 8), KnnBruteForce(query, ref, 8)));
}

// Queries from half the cloud's size to millions of cells away from a 4 m cloud (a point in the
// sky beside a room; the cell is about 0.35 m): the same neighbours as the brute force. Those
// within the grid's size of it walk the shells from the first one that reaches the grid; those
// farther are searched by brute force. (The shell walk that started at the query's own cell
// visited every empty shell between: this case took 60 s with it against 0.5 s, and `lt3d
// reproduce` spent over 20 minutes in one long video's kNN. That is a speed difference, which
// `lt3d_bench_tracker knn` measures; here only the neighbours are checked.)
TEST_CASE("grid_knn_queries_far_outside_the_cloud", "[tracker]") {
  torch::manual_seed(12);
  torch::Tensor ref = torch::rand({3000, 3}) * 4 - 2;
  ref.select(1, 2).mul_(0.25);
  // Queries in and around the cloud too: enough of them (n * m > 2e5) that Knn takes the grid.
  std::vector<torch::Tensor> far = {torch::rand({100, 3}) * 6 - 3};
  for (double distance_m : {2.0, 3.0, 4.0, 1e3, 3e4, 1e6}) {
    far.push_back(torch::randn({6, 3}) * distance_m);
    // Far along one axis only, near the cloud in the other two.
    torch::Tensor axis = torch::rand({3, 3}) - 0.5;
    for (int c = 0; c < 3; ++c) axis[c][c] = distance_m * (c == 1 ? -1 : 1);
    far.push_back(axis);
  }
  const torch::Tensor query = torch::cat(far);
  for (int k : {1, 8}) CHECK(torch::equal(Knn(query, ref, k), KnnBruteForce(query, ref, k)));
}

TEST_CASE("grid_subsample_is_sorted_barycentres", "[tracker]") {
  const torch::Tensor points = Cloud(400, 3);
  const double voxel = 0.3;
  const GridSubsampleResult grid = GridSubsample(points, voxel);
  const torch::Tensor perm = torch::randperm(400, torch::kLong);
  const GridSubsampleResult grid_perm = GridSubsample(points.index_select(0, perm), voxel);
  REQUIRE(grid.points.size(0) == grid_perm.points.size(0));
  REQUIRE(torch::allclose(grid.points, grid_perm.points, 1e-6, 1e-6));
  // Reference: barycentre of each voxel's points, voxels in lexicographic key order.
  std::map<std::array<int64_t, 3>, std::array<double, 4>> voxels;
  auto p = points.accessor<float, 2>();
  for (int i = 0; i < 400; ++i) {
    std::array<int64_t, 3> key;
    for (int c = 0; c < 3; ++c) key[c] = static_cast<int64_t>(std::floor(p[i][c] / voxel));
    auto& s = voxels[key];
    for (int c = 0; c < 3; ++c) s[c] += p[i][c];
    s[3] += 1;
  }
  REQUIRE(static_cast<int64_t>(voxels.size()) == grid.points.size(0));
  int v = 0;
  for (const auto& [key, s] : voxels) {
    for (int c = 0; c < 3; ++c) REQUIRE(grid.points[v][c].item<float>() == Approx(s[c] / s[3]).margin(1e-6));
    ++v;
  }
  auto assign = grid.assign.accessor<int64_t, 1>();
  for (int i = 0; i < 400; ++i) {
    for (int c = 0; c < 3; ++c) {
      REQUIRE(std::floor(grid.points[assign[i]][c].item<float>() / voxel) == std::floor(p[i][c] / voxel));
    }
  }
}

TEST_CASE("config_json_round_trip_and_validation", "[tracker]") {
  const TrackerConfig paper = TrackerConfig::Preset("paper");
  const TrackerConfig back = TrackerConfig::FromJson(paper.ToJson());
  REQUIRE(back.ToJson() == paper.ToJson());
  REQUIRE(back.num_points == 60000);
  nlohmann::json bad = paper.ToJson();
  bad["k"] = 0;
  REQUIRE_THROWS_WITH(TrackerConfig::FromJson(bad), Catch::Contains("'k'"));
  bad = paper.ToJson();
  bad["no_such_field"] = 1;
  REQUIRE_THROWS_WITH(TrackerConfig::FromJson(bad), Catch::Contains("no_such_field"));
  REQUIRE_THROWS(TrackerConfig::Preset("gpu"));
}

TEST_CASE("step_output_shapes_and_gradients_reach_every_group", "[tracker]") {
  const TrackerConfig config = SmallConfig();
  torch::manual_seed(0);
  TrackerNet net(config);
  {
    // The fusion output layer starts at zero (stage 2 starts at the stage-1 solution), which
    // stops gradients into the fusion module at initialisation; give it weights here.
    torch::NoGradGuard no_grad;
    for (auto& level : net->levels) level->fuse2->weight.normal_(0, 0.1);
  }
  const std::vector<torch::Tensor> clouds = {Cloud(300, 4), Cloud(280, 5) + 0.05, Cloud(290, 6)};
  const std::vector<torch::Tensor> colours = {torch::rand({300, 3}), torch::rand({280, 3}), torch::rand({290, 3})};
  const torch::Tensor queries = clouds[0].slice(0, 0, 20) + 0.01;
  const auto outputs = RunQueries(net, clouds, colours, queries, true);
  REQUIRE(config.static_gate);
  const size_t per_step = 2u * config.NumLevels() + 1;  // motion and occlusion per level, the gate
  REQUIRE(outputs.size() == 2 * per_step);
  for (size_t step = 0; step < 2; ++step) {
    for (size_t i = step * per_step; i + 1 < (step + 1) * per_step; i += 2) {
      REQUIRE(outputs[i].sizes() == torch::IntArrayRef({20, 3}));
      REQUIRE(outputs[i + 1].sizes() == torch::IntArrayRef({20}));
    }
    REQUIRE(outputs[(step + 1) * per_step - 1].sizes() == torch::IntArrayRef({20}));
  }
  torch::Tensor loss = torch::zeros({});
  for (const auto& o : outputs) loss = loss + o.abs().sum();
  loss.backward();
  for (const auto& item : net->named_parameters()) {
    INFO(item.key());
    REQUIRE(item.value().grad().defined());
    REQUIRE(item.value().grad().abs().sum().item<double>() > 0);
  }
  REQUIRE(!net->BackboneParameters().empty());
  REQUIRE(!net->FusionParameters().empty());
  REQUIRE(!net->HeadParameters().empty());
  REQUIRE(net->BackboneParameters().size() + net->FusionParameters().size() + net->HeadParameters().size() ==
          net->parameters().size());
}

TEST_CASE("outputs_are_invariant_to_point_order", "[tracker]") {
  const TrackerConfig config = SmallConfig();
  torch::manual_seed(0);
  TrackerNet net(config);
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> clouds = {Cloud(300, 7), Cloud(300, 8), Cloud(300, 9)};
  std::vector<torch::Tensor> colours = {torch::rand({300, 3}), torch::rand({300, 3}), torch::rand({300, 3})};
  const torch::Tensor queries = Cloud(25, 10) * 0.8;
  const auto reference = RunQueries(net, clouds, colours, queries, true);
  for (size_t t = 0; t < clouds.size(); ++t) {
    const torch::Tensor perm = torch::randperm(300, torch::kLong);
    clouds[t] = clouds[t].index_select(0, perm);
    colours[t] = colours[t].index_select(0, perm);
  }
  const auto permuted = RunQueries(net, clouds, colours, queries, true);
  for (size_t i = 0; i < reference.size(); ++i) REQUIRE(torch::allclose(reference[i], permuted[i], 1e-4, 1e-5));
}

TEST_CASE("selective_decoding_matches_full_decoding", "[tracker]") {
  TrackerConfig config = SmallConfig();
  config.channels = {8, 16, 32, 32};
  torch::manual_seed(0);
  TrackerNet net(config);
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> clouds = {Cloud(300, 11), Cloud(300, 12), Cloud(300, 13)};
  const std::vector<torch::Tensor> colours = {torch::rand({300, 3}), torch::rand({300, 3}), torch::rand({300, 3})};
  const torch::Tensor queries = Cloud(10, 14) * 0.5;
  net->config.selective_decoding = true;
  const auto selective = RunQueries(net, clouds, colours, queries, true);
  FramePyramid pyramid = net->Encode(clouds[0], colours[0]);
  QueryState state = net->NewState(queries);
  net->Step(pyramid, pyramid, state, false, nullptr);
  const std::vector<double> ratios = CompressionRatios(pyramid);
  REQUIRE(ratios[0] > 1.0);  // only the queries' neighbourhoods were decoded
  REQUIRE(ratios[2] == 1.0);
  net->config.selective_decoding = false;
  const auto full = RunQueries(net, clouds, colours, queries, true);
  for (size_t i = 0; i < full.size(); ++i) REQUIRE(torch::allclose(selective[i], full[i], 1e-5, 1e-6));
}

// With LibTorch's default initialisation the backbone's features hardly varied across a cloud
// (level 3: spread 0.0006 against a magnitude of 0.089 on a synthetic scene), so no point could be
// told from its neighbours and the cost volume matched nothing; InitWeights keeps the spread.
TEST_CASE("initial_backbone_features_vary_across_points", "[tracker]") {
  torch::manual_seed(3);
  TrackerNet net(TrackerConfig::Preset("cpu"));
  torch::NoGradGuard no_grad;
  const torch::Tensor cloud = torch::rand({2048, 3}) * 8.0;
  const torch::Tensor colours = torch::rand({2048, 3});
  const FramePyramid pyramid = net->Encode(cloud, colours);
  for (size_t l = 0; l < pyramid.enc.size(); ++l) {
    const double spread = pyramid.enc[l].std(0).mean().item<double>();
    const double magnitude = pyramid.enc[l].abs().mean().item<double>();
    INFO("level " << l << ": spread " << spread << ", magnitude " << magnitude);
    CHECK(spread > 0.3 * magnitude);
  }
}

// The correlation read-out: for a cloud and its translated copy, the expected rel of the
// cosine-similarity softmax points along the translation at initialisation already. Every other
// motion output is switched off (flow_out zero, corr_gain 1 at level 0 and 0 above), so the
// motion is level 0's read-out alone.
TEST_CASE("correlation_read_out_follows_a_translation", "[tracker]") {
  torch::manual_seed(5);
  TrackerNet net(SmallConfig());
  torch::NoGradGuard no_grad;
  for (auto& level : net->levels) {
    level->flow_out->weight.zero_();
    level->corr_gain.fill_(level->level == 0 ? 1.0 : 0.0);
  }
  const torch::Tensor cloud = Cloud(net->config.num_points, 11), colours = torch::rand({net->config.num_points, 3});
  const torch::Tensor shift = torch::tensor({0.08f, -0.05f, 0.03f});
  FramePyramid f0 = net->Encode(cloud, colours), f1 = net->Encode(cloud + shift, colours);
  const torch::Tensor queries = cloud;
  const int64_t m = queries.size(0);
  const StepOutput out = net->Step(f0, f1, net->NewState(queries), false, nullptr);
  const torch::Tensor cosine = torch::cosine_similarity(out.motion[0], shift.view({1, 3}).expand({m, 3}), 1);
  INFO("mean cosine " << cosine.mean().item<double>());
  // Random directions would give 0 +- 0.035 over these 300 queries.
  CHECK(cosine.mean().item<double>() > 0.15);
  // Without the read-out nothing moves.
  for (auto& level : net->levels) level->corr_gain.zero_();
  const StepOutput off = net->Step(f0, f1, net->NewState(queries), false, nullptr);
  CHECK(off.motion[0].abs().max().item<double>() == 0.0);
}

}  // namespace lt3d::tracker

namespace lt3d::tracker {
namespace {

// LibTorch's BLAS calls land in Debian's OpenBLAS (setup.sh installs libopenblas0-pthread), whose
// thread pool busy-waits a core between calls unless it is kept at one thread.
TEST_CASE("SingleThreadedBlas leaves OpenBLAS with one thread", "[tracker]") {
  using GetThreads = int (*)();
  void* get = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
  REQUIRE(get != nullptr);  // LibTorch here runs on OpenBLAS
  SingleThreadedBlas();
  CHECK(reinterpret_cast<GetThreads>(get)() == 1);
  // A product after it still runs (on the calling thread).
  const torch::Tensor a = torch::ones({64, 64});
  CHECK(a.matmul(a).sum().item<float>() == 64.f * 64.f * 64.f);
}

// TrackerConfig::refine_iterations (beyond the paper): pass i > 1 starts from pass i - 1's final
// motion. With every flow head reduced to a constant (output weights and the correlation gain zero,
// bias b_l), one pass moves a query by c = sum_l b_l * voxel_l wherever it is; two passes must move
// it by exactly 2c, three by 3c. The nearest wrong answers: passes that restart from zero (c) or
// that skip the later passes (c); the bound 1e-5 m sits far below |c| (about 0.1 m here).
TEST_CASE("refine_iterations_start_each_pass_from_the_previous_motion", "[tracker]") {
  const std::vector<torch::Tensor> clouds = {Cloud(300, 4), Cloud(280, 5) + 0.05};
  const torch::Tensor colours0 = torch::rand({300, 3}), colours1 = torch::rand({280, 3});
  const torch::Tensor queries = clouds[0].slice(0, 0, 12);
  std::vector<torch::Tensor> motion(3);
  for (int passes = 1; passes <= 3; ++passes) {
    TrackerConfig config = SmallConfig();
    config.refine_iterations = passes;
    torch::manual_seed(0);
    TrackerNet net(config);
    net->eval();
    torch::NoGradGuard no_grad;
    for (size_t l = 0; l < net->levels.size(); ++l) {
      net->levels[l]->flow_out->weight.zero_();
      net->levels[l]->corr_gain.zero_();
      net->levels[l]->flow_out->bias.copy_(torch::tensor({0.1f, -0.2f, 0.05f}) * static_cast<float>(l + 1));
    }
    FramePyramid f0 = net->Encode(clouds[0], colours0), f1 = net->Encode(clouds[1], colours1);
    QueryState next;
    motion[passes - 1] = net->Step(f0, f1, net->NewState(queries), /*fusion=*/false, &next).motion[0];
    REQUIRE(torch::allclose(next.position, queries + motion[passes - 1]));
  }
  const double c = motion[0].abs().max().item<double>();
  REQUIRE(c > 0.05);
  CHECK((motion[1] - 2 * motion[0]).abs().max().item<double>() < 1e-5);
  CHECK((motion[2] - 3 * motion[0]).abs().max().item<double>() < 1e-5);
}

TEST_CASE("refine_iterations_are_validated", "[tracker]") {
  TrackerConfig config = SmallConfig();
  config.refine_iterations = 0;
  CHECK_THROWS_WITH(config.Validate(), Catch::Contains("refine_iterations"));
  config.refine_iterations = 9;
  CHECK_THROWS_WITH(config.Validate(), Catch::Contains("refine_iterations"));
  config.refine_iterations = 2;
  CHECK_NOTHROW(config.Validate());
}

}  // namespace
}  // namespace lt3d::tracker
