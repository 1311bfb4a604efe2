#include "data_manifest/manifest.h"

#include <fstream>

#include <catch2/catch.hpp>

#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d::data_manifest {
namespace {
namespace fs = std::filesystem;

void Touch(const fs::path& path, const std::string& text = "x") {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

TEST_CASE("the shipped manifests parse and hold the documented counts") {
  const auto& all = BuiltinManifests();
  REQUIRE(all.size() >= 6);
  const Manifest& po = FindManifest("pointodyssey");
  REQUIRE(po.splits.size() == 3);
  CHECK(po.splits[0].count == 131);
  CHECK(po.splits[1].count == 15);
  CHECK(po.splits[2].count == 13);
  const Manifest& hpl = FindManifest("flyingthings3d_hpl");
  CHECK(hpl.splits[0].count == 19640);
  CHECK(hpl.splits[1].count == 3824);
  const Manifest& tv3d = FindManifest("tapvid3d");
  int minival = 0, full = 0;
  for (const auto& s : tv3d.splits) (s.name.rfind("minival", 0) == 0 ? minival : full) += *s.count;
  CHECK(minival == 150);
  CHECK(full == 1906 + 2407 + 106);
  CHECK_THROWS_AS(FindManifest("nope"), InvalidArgument);
}

TEST_CASE("CheckDataset counts videos and names what a video lacks") {
  const fs::path root = test::ScratchDir("manifest_check");
  const Manifest& po = FindManifest("pointodyssey");
  CHECK_FALSE(CheckDataset(po, root).present);
  CHECK(CheckDataset(po, root).Completeness() == "absent");

  const fs::path test_split = root / "point_odyssey" / "test";
  Touch(test_split / "seqA" / "anno.npz");
  Touch(test_split / "seqA" / "rgbs" / "rgb_00000.jpg");
  Touch(test_split / "seqA" / "depths" / "depth_00000.png");
  Touch(test_split / "seqB" / "annotations.npz");  // v1.0 annotations count
  Touch(test_split / "seqB" / "rgbs" / "rgb_00000.jpg");
  Touch(test_split / "seqC" / "depths" / "depth_00000.png");

  DatasetStatus status = CheckDataset(po, root);
  REQUIRE(status.present);
  const SplitStatus& test = status.splits[2];
  CHECK(test.found == 3);
  CHECK(test.expected == 13);
  REQUIRE(test.incomplete.size() == 2);
  CHECK(test.incomplete[0] == "seqB: lacks depths");
  CHECK(test.incomplete[1] == "seqC: lacks rgbs, one of anno.npz/annotations.npz");
  CHECK_FALSE(status.Complete());
  CHECK(status.Completeness().find("3/13 test") != std::string::npos);
  CHECK(status.ToJson()["splits"][2]["found"] == 3);
}

TEST_CASE("checksums: the SHA-256 of a file and mismatches reported by path") {
  const fs::path root = test::ScratchDir("manifest_sha");
  Touch(root / "ds" / "all" / "a.txt", "abc");
  CHECK(Sha256File(root / "ds" / "all" / "a.txt") ==
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  nlohmann::json j = {
      {"name", "tiny"},
      {"format", "hdf5"},
      {"root", "ds"},
      {"splits", {{{"name", "all"}, {"path", "all"}, {"count", 1}}}},
      {"entry", {{"kind", "file"}, {"extension", ".txt"}}},
      {"files",
       {{{"path", "all/a.txt"}, {"sha256", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"}},
        {{"path", "all/b.txt"}, {"sha256", std::string(64, '0')}}}}};
  Manifest m = ParseManifest(j, "tiny.json");
  VerifyOptions options;
  options.check_checksums = true;
  DatasetStatus status = CheckDataset(m, root, options);
  CHECK(status.checksums_checked == 2);
  REQUIRE(status.checksum_failures.size() == 1);
  CHECK(status.checksum_failures[0] == "all/b.txt: missing");
  Touch(root / "ds" / "all" / "b.txt", "abd");
  status = CheckDataset(m, root, options);
  REQUIRE(status.checksum_failures.size() == 1);
  CHECK(status.checksum_failures[0] == "all/b.txt: sha256 differs");
}

TEST_CASE("malformed manifests are rejected with the file and field named") {
  nlohmann::json j = {{"name", "x"}, {"format", "hdf5"}, {"root", "x"}, {"splits", nlohmann::json::array()}};
  try {
    ParseManifest(j, "x.json");
    FAIL("expected a FormatError");
  } catch (const FormatError& e) {
    CHECK(std::string(e.what()) == "x.json: 'splits' must be a non-empty list");
  }
  j["splits"] = {{{"name", "a"}, {"path", "a"}, {"count", -3}}};
  j["entry"] = {{"kind", "folder"}};
  CHECK_THROWS_WITH(ParseManifest(j, "x.json"), Catch::Contains("count must be a non-negative integer"));
}

}  // namespace
}  // namespace lt3d::data_manifest
