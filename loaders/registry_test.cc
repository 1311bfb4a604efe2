#include "loaders/registry.h"

#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "synth/options.h"
#include "synth/synth.h"
#include "tests/test_util.h"

namespace lt3d {
namespace fs = std::filesystem;

TEST_CASE("registry: one loader per known format, unknown names list the known ones") {
  REQUIRE(Loaders().size() == KnownFormats().size());
  for (size_t k = 0; k < Loaders().size(); ++k) {
    CHECK(Loaders()[k].name == KnownFormats()[k]);
    CHECK(!Loaders()[k].description.empty());
  }
  try {
    FindLoader("davis");
    FAIL("expected InvalidArgument");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("pointodyssey") != std::string::npos);
  }
}

TEST_CASE("registry: synth specs open the generator's sequences and pairs") {
  const DataSpec spec = ParseDataSpec("synth:kubric:7");
  CHECK(ListSequences(spec) == std::vector<std::string>{"kubric_seed7"});
  const Sequence seq = OpenSequence(spec);
  CHECK(seq.name == "kubric_seed7");
  CHECK(seq.source_format == "synth");
  CHECK(seq.Validate().empty());

  const std::vector<SceneFlowPair> two = OpenSceneFlowPairs(ParseDataSpec("synth:flyingthings:3"), 2);
  REQUIRE(two.size() == 2);
  const std::vector<SceneFlowPair> all =
      synth::GenerateSceneFlowPairs(synth::OptionsForSpec("flyingthings:3"));
  REQUIRE(all.size() == 4);
  CHECK(two[1].name == all[1].name);
  CHECK(two[1].pc1 == all[1].pc1);
  CHECK(two[1].flow == all[1].flow);
}

TEST_CASE("registry: hdf5 files round-trip through OpenSequence and OpenSceneFlowPairs") {
  const fs::path dir = test::ScratchDir("registry_hdf5");
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.num_frames = 3;
  options.width = 48;
  options.height = 32;
  options.num_tracks = 8;
  const Sequence seq = synth::GenerateSequence(options);
  WriteSequenceHdf5(dir / "seqs" / "a.h5", seq);
  const DataSpec spec = ParseDataSpec((dir / "seqs" / "a.h5").string());
  CHECK(spec.format == "hdf5");
  CHECK(ListSequences(spec) == std::vector<std::string>{seq.name});
  const Sequence loaded = OpenSequence(spec, seq.name);
  CHECK(loaded.NumFrames() == 3);
  CHECK(loaded.gt->xyz == seq.gt->xyz);
  CHECK(ListSequences(ParseDataSpec("hdf5:" + (dir / "seqs").string())) ==
        std::vector<std::string>{seq.name});
  CHECK_THROWS_AS(OpenSceneFlowPairs(spec), InvalidArgument);

  synth::SynthOptions flow = synth::ParsePreset("flyingthings");
  flow.num_frames = 3;
  flow.width = 48;
  flow.height = 32;
  flow.flow_points = 100;
  WriteSceneFlowPairsHdf5(dir / "pairs.h5", synth::GenerateSceneFlowPairs(flow));
  const DataSpec pairs_spec = ParseDataSpec((dir / "pairs.h5").string());
  CHECK(OpenSceneFlowPairs(pairs_spec).size() == 2);
  CHECK(OpenSceneFlowPairs(pairs_spec, 1).size() == 1);
  CHECK_THROWS_AS(ListSequences(pairs_spec), InvalidArgument);
}

TEST_CASE("registry: scene-flow formats refuse ListSequences with a clear error") {
  const fs::path dir = test::ScratchDir("registry_hpl") / "val" / "0001";
  fs::create_directories(dir);
  const DataSpec spec = ParseDataSpec("flyingthings-hpl:" + dir.string());
  try {
    ListSequences(spec);
    FAIL("expected InvalidArgument");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("scene-flow") != std::string::npos);
  }
}

}  // namespace lt3d
