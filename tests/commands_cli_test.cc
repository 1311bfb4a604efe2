// Every subcommand of the binary: its --help, one run that succeeds and one that fails with the
// documented exit code (1 and one "lt3d: error:" line naming the input for a known error, 2 for
// a usage error). The runs are small (a 4-frame 48x48 video, a tracker of 200 points trained for
// two steps), so the whole file takes seconds; the long runs of `reproduce` are in
// reproduce_*_test.cc and resume_test.cc.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "tests/cli_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using test::RunLt3d;

std::vector<std::string> Commands() {
  std::vector<std::string> commands = {"baseline", "check-golden", "compare", "data", "eval", "info",
                                       "lift",     "reproduce",    "synth"};
#ifdef LT3D_HAVE_TRACKER
  commands.insert(commands.end(), {"track", "train"});
#endif
  return commands;
}

// A known error: exit code 1 and a line "lt3d: error: ..." that names `names` (after what the
// command printed before it failed, such as `data verify`'s report).
void ExpectError(const test::RunResult& run, const std::string& names) {
  INFO(run.output);
  CHECK(run.exit_code == 1);
  const std::string text = "\n" + run.output;
  const size_t at = text.find("\nlt3d: error: ");
  REQUIRE(at != std::string::npos);
  CHECK(text.substr(at + 1, text.find('\n', at + 1) - at - 1).find(names) != std::string::npos);
}

// A 4-frame 48x48 kubric-like video with 16 tracks, written once per process.
const fs::path& SmallVideo() {
  static const fs::path video = [] {
    const fs::path dir = test::ScratchDir("commands_" + std::to_string(::getpid()));
    const auto run = RunLt3d("-q synth --preset kubric --seed 3 --frames 4 --width 48 --height 48 --tracks 16 --out " +
                             (dir / "data").string());
    REQUIRE(run.exit_code == 0);
    return dir / "data" / "kubric_seed3.h5";
  }();
  return video;
}

TEST_CASE("lt3d --help lists every command, and each documents itself with --help") {
  const auto help = RunLt3d("--help");
  REQUIRE(help.exit_code == 0);
  for (const std::string& cmd : Commands()) {
    INFO(cmd);
    CHECK(help.output.find("  " + cmd + " ") != std::string::npos);
    const auto sub = RunLt3d(cmd + " --help");
    CHECK(sub.exit_code == 0);
    CHECK(sub.output.find("Usage") != std::string::npos);
    CHECK(sub.output.find("--help") != std::string::npos);
    // An unknown option is a usage error.
    CHECK(RunLt3d(cmd + " --no-such-option").exit_code == 2);
  }
  for (const char* sub : {"list", "verify", "convert"}) {
    INFO(sub);
    const auto run = RunLt3d(std::string("data ") + sub + " --help");
    CHECK(run.exit_code == 0);
    CHECK(run.output.find("Usage") != std::string::npos);
  }
}

TEST_CASE("info lift eval and baseline: one good and one bad run each") {
  const fs::path video = SmallVideo();
  const fs::path dir = video.parent_path().parent_path();
  const auto info = RunLt3d("info " + video.string() + " --json");
  INFO(info.output);
  REQUIRE(info.exit_code == 0);
  CHECK(info.output.find("kubric_seed3") != std::string::npos);
  ExpectError(RunLt3d("info " + (dir / "absent.h5").string()), (dir / "absent.h5").string());

  const fs::path pred = dir / "lift" / "pred.h5";
  REQUIRE(RunLt3d("-q lift --data " + video.string() + " --interp nearest --out " + pred.string()).exit_code == 0);
  CHECK(fs::exists(pred));
  CHECK(RunLt3d("lift --data " + video.string() + " --interp cubic --out " + (dir / "x.h5").string()).exit_code == 2);

  const fs::path results = dir / "eval" / "results.json";
  REQUIRE(RunLt3d("-q eval --gt " + video.string() + " --pred " + pred.string() + " --metrics seed3d --bootstrap 0 --out " +
                  results.string())
              .exit_code == 0);
  CHECK(fs::exists(results));
  ExpectError(RunLt3d("eval --gt " + video.string() + " --pred " + (dir / "none.h5").string() + " --out " +
                      (dir / "eval2" / "results.json").string()),
              (dir / "none.h5").string());
  CHECK_FALSE(fs::exists(dir / "eval2" / "results.json"));

  const fs::path klt = dir / "klt.h5";
  REQUIRE(RunLt3d("-q baseline klt --data " + video.string() + " --out " + klt.string()).exit_code == 0);
  CHECK(fs::exists(klt));
  ExpectError(RunLt3d("baseline no-such-baseline --data " + video.string() + " --out " + (dir / "y.h5").string()),
              "no-such-baseline");
}

TEST_CASE("synth and reproduce: a good synth run and bad options of both") {
  const fs::path dir = test::ScratchDir("commands_synth");
  const auto good = RunLt3d("-q synth --preset flyingthings --seed 1 --out " + (dir / "ft").string());
  INFO(good.output);
  CHECK(good.exit_code == 0);
  CHECK_FALSE(fs::is_empty(dir / "ft"));
  CHECK(RunLt3d("synth --preset no-such-preset --seed 1 --out " + (dir / "x").string()).exit_code == 2);
  // reproduce refuses an unknown suite before it writes anything.
  const auto bad = RunLt3d("reproduce --suite no-such-suite --out " + (dir / "r").string());
  INFO(bad.output);
  CHECK((bad.exit_code == 1 || bad.exit_code == 2));
  CHECK(bad.output.find("no-such-suite") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "r" / "results.json"));
}

TEST_CASE("check-golden passes the shared golden vectors and fails a changed one") {
  const fs::path golden = test::SharedDir() / "data" / "golden" / "reference_formulas.json";
  const auto pass = RunLt3d("check-golden " + golden.string());
  INFO(pass.output);
  REQUIRE(pass.exit_code == 0);
  CHECK(pass.output.find(" passed, 0 failed") != std::string::npos);

  std::ifstream in(golden);
  nlohmann::json root = nlohmann::json::parse(in);
  root["cases"][0]["expected"]["delta_avg"] = root["cases"][0]["expected"]["delta_avg"].get<double>() + 1e-4;
  const fs::path changed = test::ScratchDir("commands_golden") / "changed.json";
  std::ofstream(changed) << root.dump();
  const auto fail = RunLt3d("check-golden " + changed.string());
  INFO(fail.output);
  CHECK(fail.exit_code == 1);
  CHECK(fail.output.find(" passed, 1 failed") != std::string::npos);
  CHECK(fail.output.find(changed.string() + ": ") != std::string::npos);  // the mismatch names its file
  CHECK(RunLt3d("check-golden " + (changed.parent_path() / "absent.json").string()).exit_code == 2);
}

TEST_CASE("compare: equal bundles pass and a moved value exits 1") {
  const fs::path dir = test::ScratchDir("commands_compare");
  const nlohmann::json a = {{"summary", {{"seed3d", {{"delta_avg", {{"mean", 0.7}, {"num_videos", 4}}}}}}}};
  nlohmann::json b = a;
  b["summary"]["seed3d"]["delta_avg"]["mean"] = 0.69;
  std::ofstream(dir / "a.json") << a.dump();
  std::ofstream(dir / "b.json") << b.dump();
  const auto same = RunLt3d("compare " + (dir / "a.json").string() + " " + (dir / "a.json").string());
  INFO(same.output);
  CHECK(same.exit_code == 0);
  CHECK(same.output.find("2 values compared, 0 moved, 0 beyond tolerance") != std::string::npos);
  const auto moved = RunLt3d("compare " + (dir / "a.json").string() + " " + (dir / "b.json").string() + " --json " +
                             (dir / "diff.json").string());
  INFO(moved.output);
  CHECK(moved.exit_code == 1);
  CHECK(moved.output.find("FAIL seed3d/delta_avg") != std::string::npos);
  CHECK(moved.output.find("lt3d: error: 1 values moved beyond tolerance") != std::string::npos);
  std::ifstream diff(dir / "diff.json");
  CHECK(nlohmann::json::parse(diff)["failures"] == 1);
}

TEST_CASE("data: list an empty and a filled data root then convert and verify") {
  const fs::path root = test::ScratchDir("commands_data");
  const auto empty = RunLt3d("data --root " + (root / "empty").string() + " list --json " + (root / "list.json").string());
  INFO(empty.output);
  REQUIRE(empty.exit_code == 0);
  CHECK(empty.output.find("pointodyssey") != std::string::npos);
  CHECK(empty.output.find("present") == std::string::npos);
  {
    std::ifstream in(root / "list.json");
    CHECK(nlohmann::json::parse(in).size() == 6);  // data_manifest/manifests/*.json
  }

  // One synthetic PointOdyssey test sequence under the manifest's folder.
  const fs::path filled = root / "filled";
  const auto synth = RunLt3d("-q synth --preset odyssey --seed 4 --frames 4 --width 48 --height 32 --tracks 8 "
                             "--format pointodyssey --out " + (filled / "point_odyssey" / "test").string());
  INFO(synth.output);
  REQUIRE(synth.exit_code == 0);
  const auto list = RunLt3d("data --root " + filled.string() + " list");
  INFO(list.output);
  CHECK(list.exit_code == 0);
  CHECK(list.output.find("present") != std::string::npos);
  const fs::path out = root / "converted";
  const auto convert = RunLt3d("-q data --root " + filled.string() + " convert pointodyssey --out " + out.string());
  INFO(convert.output);
  CHECK(convert.exit_code == 0);
  int h5 = 0;
  for (const auto& entry : fs::recursive_directory_iterator(out)) h5 += entry.path().extension() == ".h5";
  CHECK(h5 == 1);

  // 1 of 13 test sequences: incomplete.
  ExpectError(RunLt3d("data --root " + filled.string() + " verify pointodyssey"), "pointodyssey");
  ExpectError(RunLt3d("data --root " + filled.string() + " verify no-such-dataset"), "no-such-dataset");
  CHECK(RunLt3d("data --root " + filled.string()).exit_code == 2);  // no sub-command
}

#ifdef LT3D_HAVE_TRACKER
// A tracker of 200 points with two small levels (the shape of tracker/train_test.cc's tiny one).
const char* kTinyConfig = R"({"num_points": 200, "voxel_base": 0.3, "channels": [8, 16], "k": 6, "query_dim": 16,
  "cost_dim": 8, "pcf_heads": 2, "train_width": 48, "train_height": 48, "clip_frames": 3, "train_queries": 12,
  "sceneflow_points": 24, "samples_per_scene": 2})";

TEST_CASE("train and track: a tiny model trained two steps per stage tracks a video and bad inputs fail") {
  const fs::path video = SmallVideo();
  const fs::path dir = test::ScratchDir("commands_train");
  std::ofstream(dir / "tiny.json") << kTinyConfig;
  const fs::path model = dir / "model";
  const std::string common = " --config " + (dir / "tiny.json").string() + " --out " + model.string() +
                             " --steps 2 --val-scenes 0 --log-every 1 --seed 1";
  const auto stage1 = RunLt3d("-j 1 -q train --stage sceneflow" + common);
  INFO(stage1.output);
  REQUIRE(stage1.exit_code == 0);
  CHECK(stage1.output.find("2 steps") != std::string::npos);
  REQUIRE(fs::exists(model / "sceneflow.pt"));
  const auto stage2 = RunLt3d("-j 1 -q train --stage track" + common);
  INFO(stage2.output);
  REQUIRE(stage2.exit_code == 0);
  REQUIRE(fs::exists(model / "track.pt"));

  for (const bool chain : {false, true}) {
    INFO("chain " << chain);
    const fs::path pred = dir / (chain ? "chain.h5" : "track.h5");
    const auto track = RunLt3d("-j 1 -q track --data " + video.string() + " --checkpoint " +
                               (model / (chain ? "sceneflow.pt" : "track.pt")).string() + (chain ? " --chain" : "") +
                               " --out " + pred.string());
    INFO(track.output);
    CHECK(track.exit_code == 0);
    CHECK(fs::exists(pred));
    const auto info = RunLt3d("info " + pred.string());
    CHECK(info.exit_code == 0);
  }

  // The message names the config.json the checkpoint's folder lacks (tracker/, not the .pt itself).
  ExpectError(RunLt3d("track --data " + video.string() + " --checkpoint " + (dir / "absent.pt").string() + " --out " +
                      (dir / "x.h5").string()),
              dir.string());
  CHECK_FALSE(fs::exists(dir / "x.h5"));
  std::ofstream(dir / "bad.json") << R"({"no_such_field": 1})";
  ExpectError(RunLt3d("train --stage sceneflow --config " + (dir / "bad.json").string() + " --out " +
                      (dir / "bad").string() + " --steps 1"),
              (dir / "bad.json").string());
  CHECK(RunLt3d("train --stage no-such-stage --out " + (dir / "bad").string()).exit_code == 2);
  // The cue's confirmation of moves takes a step count: a negative one is refused, nothing written.
  const auto negative = RunLt3d("track --data " + video.string() + " --confirm-after -1 --out " + (dir / "y.h5").string());
  CHECK(negative.exit_code == 2);
  CHECK(negative.output.find("--confirm-after") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "y.h5"));
}
#endif

}  // namespace
}  // namespace lt3d
