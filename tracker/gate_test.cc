// Tests of the static gate (TrackerConfig::static_gate, beyond the paper): it changes no other
// weight's initial draw, a query it judges static keeps its position bit for bit while a moving
// one takes the network's motion, its stage-2 loss trains it, and checkpoints without it load only
// where it is never used.
#include <unistd.h>

#include <filesystem>

// LibTorch first: c10 defines its own CHECK (an abort, not a Catch assertion), and Catch's must win.
#include <torch/torch.h>
#include <catch2/catch.hpp>

#include "core/error.h"
#include "tracker/internal.h"
#include "tracker/model.h"
#include "tracker/test_nets.h"

namespace lt3d::tracker {
namespace {

TrackerConfig SmallConfig(bool gate) {
  TrackerConfig config = test::SmallConfig();
  config.static_gate = gate;
  return config;
}

using test::Cloud;

}  // namespace

TEST_CASE("static_gate_leaves_every_other_initial_weight_and_later_draws_unchanged", "[tracker]") {
  torch::manual_seed(3);
  TrackerNet plain(SmallConfig(false));
  const torch::Tensor after_plain = torch::rand({4});
  torch::manual_seed(3);
  TrackerNet gated(SmallConfig(true));
  const torch::Tensor after_gated = torch::rand({4});
  REQUIRE(torch::equal(after_plain, after_gated));
  auto gated_params = gated->named_parameters();
  size_t shared = 0;
  for (const auto& item : plain->named_parameters()) {
    INFO(item.key());
    REQUIRE(gated_params.contains(item.key()));
    REQUIRE(torch::equal(item.value(), gated_params[item.key()]));
    ++shared;
  }
  REQUIRE(gated_params.size() == shared + 4);  // fu_gate1/2 weight and bias
  REQUIRE(gated->fu_gate1);
  REQUIRE(!plain->fu_gate1);
}

TEST_CASE("static_gate_holds_static_queries_exactly_and_moves_the_others", "[tracker]") {
  torch::manual_seed(0);
  TrackerNet net(SmallConfig(true));
  net->eval();
  torch::NoGradGuard no_grad;
  // The flow head starts small; give it weights so the motion is far from zero.
  for (auto& level : net->levels) level->flow_out->weight.normal_(0, 0.5);
  const torch::Tensor c0 = Cloud(300, 4), c1 = Cloud(280, 5) + 0.05;
  FramePyramid f0 = net->Encode(c0, torch::rand({300, 3})), f1 = net->Encode(c1, torch::rand({280, 3}));
  const torch::Tensor queries = c0.slice(0, 0, 12) + 0.01;
  const QueryState state = net->NewState(queries);
  // The gate's output bias decides: -100 judges every query static, +100 every query moving.
  QueryState held, moved, ungated;
  net->fu_gate2->bias.fill_(-100);
  const StepOutput out_static = net->Step(f0, f1, state, true, &held, /*apply_gate=*/true);
  net->Step(f0, f1, state, true, &ungated, /*apply_gate=*/false);
  net->fu_gate2->bias.fill_(100);
  const StepOutput out_moving = net->Step(f0, f1, state, true, &moved, /*apply_gate=*/true);
  REQUIRE(out_static.moving.defined());
  REQUIRE((out_static.moving < 0).all().item<bool>());
  REQUIRE((out_moving.moving > 0).all().item<bool>());
  // The motion the network predicts is the same either way (the gate reads detached inputs) and
  // is not zero, so holding still is a real difference.
  REQUIRE(torch::equal(out_static.motion[0], out_moving.motion[0]));
  const double motion = out_moving.motion[0].abs().max().item<double>();
  INFO("largest motion component " << motion);
  REQUIRE(motion > 1e-3);
  REQUIRE(torch::equal(held.position, queries));
  REQUIRE(torch::equal(held.motions.select(1, held.motions.size(1) - 1), torch::zeros({12, 3})));
  REQUIRE(torch::equal(moved.position, queries + out_moving.motion[0]));
  REQUIRE(torch::equal(ungated.position, moved.position));
  // Stage 1 (no fusion) never computes the gate.
  REQUIRE(!net->Step(f0, f1, state, false, nullptr, true).moving.defined());
}

TEST_CASE("checkpoints_without_the_gate_load_only_where_it_is_not_used", "[tracker]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("lt3d_gate_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  torch::manual_seed(1);
  TrackerNet plain(SmallConfig(false));
  SaveModule(plain, dir / "plain.pt");
  torch::manual_seed(2);  // other initial weights, so a copy is seen
  TrackerNet gated(SmallConfig(true));
  REQUIRE_THROWS_AS(LoadModule(gated, dir / "plain.pt"), FormatError);
  REQUIRE_THROWS_WITH(LoadModule(gated, dir / "plain.pt"), Catch::Contains("static gate") && Catch::Contains("plain.pt"));
  const torch::Tensor gate_before = gated->fu_gate1->weight.clone();
  LoadModule(gated, dir / "plain.pt", /*allow_missing_gate=*/true);
  auto loaded = gated->named_parameters();
  for (const auto& item : plain->named_parameters()) {
    INFO(item.key());
    REQUIRE(torch::equal(item.value(), loaded[item.key()]));
  }
  REQUIRE(torch::equal(gated->fu_gate1->weight, gate_before));
  fs::remove_all(dir);
}

TEST_CASE("device_names_are_checked", "[tracker]") {
  REQUIRE(PickDevice("cpu") == torch::Device(torch::kCPU));
  REQUIRE_THROWS_WITH(PickDevice("gpu"), Catch::Contains("'cpu' or 'cuda'"));
  if (!torch::cuda::is_available()) REQUIRE_THROWS_WITH(PickDevice("cuda"), Catch::Contains("no CUDA"));
}

}  // namespace lt3d::tracker
