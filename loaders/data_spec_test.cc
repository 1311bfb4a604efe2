#include "loaders/data_spec.h"

#include <cstdlib>
#include <fstream>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d {
namespace fs = std::filesystem;

namespace {

void Touch(const fs::path& path) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "x";
}

}  // namespace

TEST_CASE("DataRoot prefers the argument, then LT3D_DATA_ROOT, then ~/lt3d_data") {
  CHECK(DataRoot("/data/x") == fs::path("/data/x"));
  setenv("LT3D_DATA_ROOT", "/env/root", 1);
  CHECK(DataRoot() == fs::path("/env/root"));
  CHECK(DataRoot("/arg") == fs::path("/arg"));
  unsetenv("LT3D_DATA_ROOT");
  setenv("HOME", "/home/someone", 1);
  CHECK(DataRoot() == fs::path("/home/someone/lt3d_data"));
}

TEST_CASE("ParseDataSpec splits FORMAT:PATH and guesses the format from the path") {
  const fs::path dir = test::ScratchDir("data_spec_guess");
  Touch(dir / "po/test/ani11/anno.npz");
  Touch(dir / "lsf/seq1/track.npz");
  Touch(dir / "kub/metadata.json");
  Touch(dir / "hpl/val/0001/pc1.npy");
  fs::create_directories(dir / "ft/disparity");
  Touch(dir / "x.h5");

  const DataSpec explicit_spec = ParseDataSpec("pointodyssey:" + (dir / "po/test").string());
  CHECK(explicit_spec.format == "pointodyssey");
  CHECK(explicit_spec.path == dir / "po/test");
  CHECK(explicit_spec.text == "pointodyssey:" + (dir / "po/test").string());

  CHECK(ParseDataSpec((dir / "po/test/ani11").string()).format == "pointodyssey");
  CHECK(ParseDataSpec((dir / "po/test").string()).format == "pointodyssey");
  CHECK(ParseDataSpec((dir / "po").string()).format == "pointodyssey");
  CHECK(ParseDataSpec((dir / "lsf/seq1").string()).format == "lsfodyssey");
  CHECK(ParseDataSpec((dir / "lsf").string()).format == "lsfodyssey");
  CHECK(ParseDataSpec((dir / "kub").string()).format == "kubric");
  CHECK(ParseDataSpec((dir / "hpl").string()).format == "flyingthings-hpl");
  CHECK(ParseDataSpec((dir / "ft").string()).format == "flyingthings");
  CHECK(ParseDataSpec((dir / "x.h5").string()).format == "hdf5");
}

TEST_CASE("ParseDataSpec resolves relative paths under the data root") {
  const fs::path dir = test::ScratchDir("data_spec_root");
  Touch(dir / "PointOdyssey/test/ani11/anno.npz");
  const DataSpec spec = ParseDataSpec("pointodyssey:PointOdyssey/test", dir.string());
  CHECK(spec.path == dir / "PointOdyssey/test");
}

TEST_CASE("ParseDataSpec keeps synth specs and rejects unknown formats with the list") {
  const DataSpec synth = ParseDataSpec("synth:kubric:7");
  CHECK(synth.format == "synth");
  CHECK(synth.path == fs::path("kubric:7"));
  CHECK(ParseDataSpec("synth:odyssey").path == fs::path("odyssey"));
  CHECK_THROWS_AS(ParseDataSpec("synth:movi:1"), InvalidArgument);
  CHECK_THROWS_AS(ParseDataSpec("synth:kubric:x"), InvalidArgument);
  CHECK_THROWS_AS(ParseDataSpec(""), InvalidArgument);
  try {
    ParseDataSpec("davis:/nowhere/at/all");
    FAIL("expected InvalidArgument");
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    CHECK(message.find("davis") != std::string::npos);
    CHECK(message.find("pointodyssey") != std::string::npos);
    CHECK(message.find("tapvid3d") != std::string::npos);
  }
  CHECK_THROWS_AS(ParseDataSpec("pointodyssey:/nowhere/at/all"), IoError);
  const fs::path dir = test::ScratchDir("data_spec_unknown");
  Touch(dir / "readme.txt");
  CHECK_THROWS_AS(ParseDataSpec(dir.string()), InvalidArgument);
}

}  // namespace lt3d
