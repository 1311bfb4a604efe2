#include "loaders/registry.h"

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/hdf5_io.h"
#include "synth/options.h"
#include "synth/synth.h"
#include "synth/write_flyingthings.h"
#include "synth/write_kubric.h"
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

  const std::vector<SceneFlowPair> two =
      OpenSceneFlowPairs(ParseDataSpec("synth:flyingthings:3"), 2);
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
  // Converted datasets keep split folders: a folder spec finds files below it, by header name
  // (a.h5 is named after the sequence, not the file) and through the DIR/NAME.h5 shortcut.
  options.seed = 1;
  const Sequence other = synth::GenerateSequence(options);
  WriteSequenceHdf5(dir / "seqs" / "test" / (other.name + ".h5"), other);
  const DataSpec folder = ParseDataSpec((dir / "seqs").string());
  CHECK(folder.format == "hdf5");
  fs::create_directories(dir / "converted");
  fs::rename(dir / "seqs" / "test", dir / "converted" / "test");
  CHECK(ParseDataSpec((dir / "converted").string()).format == "hdf5");
  fs::rename(dir / "converted" / "test", dir / "seqs" / "test");
  CHECK(ListSequences(folder) == std::vector<std::string>{"kubric_seed0", "kubric_seed1"});
  CHECK(OpenSequence(folder, "kubric_seed1").gt->xyz == other.gt->xyz);
  const DataSpec test_split = ParseDataSpec((dir / "seqs" / "test").string());
  CHECK(OpenSequence(test_split, "kubric_seed1").gt->xyz == other.gt->xyz);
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

namespace lt3d {

TEST_CASE("registry: Kubric clips are listed by folder name under a split root") {
  const fs::path root = test::ScratchDir("registry_kubric");
  synth::SynthOptions options = synth::ParsePreset("kubric");
  options.num_frames = 3;
  options.width = 48;
  options.height = 48;
  options.num_tracks = 8;
  for (uint64_t seed : {1, 2}) {
    options.seed = seed;
    synth::WriteKubric(synth::SynthScene(options), root / "train" / fmt::format("clip{}", seed));
  }
  const DataSpec spec = ParseDataSpec(root.string());
  CHECK(spec.format == "kubric");
  CHECK(ListSequences(spec) == std::vector<std::string>{"clip1", "clip2"});
  const Sequence seq = OpenSequence(spec, "clip2");
  CHECK(seq.name == "clip2");
  CHECK(seq.source_format == "kubric");
  CHECK(seq.NumFrames() == 3);
  CHECK_THROWS_AS(OpenSceneFlowPairs(spec), InvalidArgument);
}

TEST_CASE("registry: FlyingThings3D release and HPL folders give scene-flow pairs") {
  const fs::path root = test::ScratchDir("registry_flyingthings");
  // The release format fixes the camera (960x540, f = 1050): keep the preset's size, one pair.
  synth::SynthOptions release_options = synth::ParsePreset("flyingthings");
  release_options.num_frames = 2;
  synth::WriteFlyingThings(synth::SynthScene(release_options), root / "release");
  const DataSpec release = ParseDataSpec((root / "release").string());
  CHECK(release.format == "flyingthings");
  CHECK(OpenSceneFlowPairs(release).size() == 1);
  CHECK_THROWS_AS(ListSequences(release), InvalidArgument);

  synth::SynthOptions options = synth::ParsePreset("flyingthings");
  options.num_frames = 3;
  options.width = 64;
  options.height = 40;
  options.flow_points = 50;
  synth::WriteFlyingThingsHpl(synth::GenerateSceneFlowPairs(options), root / "hpl");
  const DataSpec hpl = ParseDataSpec((root / "hpl").string());
  CHECK(hpl.format == "flyingthings-hpl");
  CHECK(OpenSceneFlowPairs(hpl).size() == 2);
  const std::vector<SceneFlowPair> pairs = OpenSceneFlowPairs(hpl, 1);
  REQUIRE(pairs.size() == 1);
  CHECK(pairs[0].pc1.rows() > 0);
}

}  // namespace lt3d
