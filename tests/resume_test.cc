// No lost results: `lt3d reproduce` and `lt3d eval` killed with SIGKILL at seeded random moments
// leave no truncated output (every .h5 is a complete lt3d file, every .json parses, every .csv
// ends with its last line; only AtomicFile temporaries "<target>.tmp.<pid>.<n>[.ext]" of the killed
// processes may remain, and readers ignore them), and a rerun resumes from the per-video cache to
// the same final numbers as an uninterrupted run.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/hdf5_io.h"
#include "tests/cli_runner.h"
#include "tests/kill_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using test::CheckNoTruncatedOutput;
using test::Outcome;
using test::RunAndKill;
using test::RunToEnd;
using test::Slurp;

// The complete data files and predictions under a reproduce output folder (what its cache holds),
// with their modification times. AtomicFile writes each one by renaming a new temporary over it,
// so a file the rerun recomputed has a new time even when its bytes are the same.
std::map<fs::path, fs::file_time_type> CachedOutputs(const fs::path& dir) {
  std::map<fs::path, fs::file_time_type> out;
  for (const char* sub : {"data", "predictions"}) {
    if (!fs::exists(dir / sub)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(dir / sub)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && entry.path().extension() == ".h5" && name.find(".tmp.") == std::string::npos) {
        out[entry.path()] = fs::last_write_time(entry.path());
      }
    }
  }
  return out;
}

// A reduced suite: 2 Kubric-like videos and one 48-frame long video, so that a full run takes
// seconds (a few tens under sanitizers) and the kills land in different stages.
std::vector<std::string> ReproduceArgs(const fs::path& out) {
  return {"--quiet",        "reproduce",      "--out",          out.string(), "--kubric-videos",
          "2",              "--odyssey-videos", "1",            "--odyssey-frames", "48",
          "--flyingthings-scenes", "1",       "--trackers-2d",  "oracle2d,klt", "--interps",
          "bilinear",       "--bootstrap",    "50", "--no-tracker"};
}

TEST_CASE("lt3d reproduce killed at random moments resumes to the uninterrupted results") {
  const fs::path dir = test::ScratchDir("resume_reproduce");
  const fs::path reference = dir / "reference";
  const auto start = std::chrono::steady_clock::now();
  REQUIRE(RunToEnd(ReproduceArgs(reference)) == 0);
  const auto full_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count();
  const nlohmann::json expected = nlohmann::json::parse(Slurp(reference / "results.json"));
  REQUIRE(expected.contains("methods"));

  // Seeded kill moments spread over the length of a full run; each killed run continues the
  // cache of the previous ones.
  const fs::path resumed = dir / "resumed";
  std::mt19937 rng(8);
  // Each moment is at most a sixth of a full run, so three kills together stop the work before
  // half of it is cached and every run is still busy when its kill comes, however fast the machine.
  std::uniform_int_distribution<long> moment(std::max<long>(full_ms / 30, 20), std::max<long>(full_ms / 6, 40));
  std::set<pid_t> killed_pids;
  int kills = 0;
  for (int attempt = 0; attempt < 6 && kills < 3; ++attempt) {
    const Outcome outcome = RunAndKill(ReproduceArgs(resumed), std::chrono::milliseconds(moment(rng)));
    if (outcome.killed) {
      ++kills;
      killed_pids.insert(outcome.pid);
    }
    for (long pid : CheckNoTruncatedOutput(resumed)) CHECK(killed_pids.count(static_cast<pid_t>(pid)) == 1);
    if (!outcome.killed) break;  // it finished: the cache covered everything
  }
  CHECK(kills >= 3);

  // The final run must take what the killed runs finished from the cache, not recompute it
  // (ignoring the cache would give the same numbers): every complete file keeps its time, and
  // reproduce.json counts the data files found cached.
  const auto cached = CachedOutputs(resumed);
  REQUIRE_FALSE(cached.empty());
  const auto cached_data = std::count_if(cached.begin(), cached.end(), [&](const auto& entry) {
    return entry.first.parent_path().parent_path() == resumed / "data";
  });
  REQUIRE(RunToEnd(ReproduceArgs(resumed)) == 0);
  for (const auto& [path, time] : cached) {
    INFO(path.string());
    CHECK(fs::last_write_time(path) == time);
  }
  const auto finished = CachedOutputs(resumed);
  CHECK(finished.size() > cached.size());  // and it computed the rest
  CHECK(finished.size() == CachedOutputs(reference).size());
  const nlohmann::json report = nlohmann::json::parse(Slurp(resumed / "reproduce.json"));
  long reported_cached = 0;
  for (const auto& d : report.at("data")) reported_cached += d.at("cached").get<bool>() ? 1 : 0;
  CHECK(reported_cached == cached_data);
  // The final run left none of its own temporaries; killed runs' ones are ignored.
  for (long pid : CheckNoTruncatedOutput(resumed)) CHECK(killed_pids.count(static_cast<pid_t>(pid)) == 1);
  const nlohmann::json actual = nlohmann::json::parse(Slurp(resumed / "results.json"));
  REQUIRE(actual.contains("methods"));
  CHECK(actual["methods"] == expected["methods"]);
}

TEST_CASE("lt3d eval killed at random moments leaves no partial results and reruns the same") {
  const fs::path dir = test::ScratchDir("resume_eval");
  const auto synth = test::RunLt3d("--quiet synth --preset kubric --seed 3 --frames 24 --width 96 --height 96 "
                                   "--tracks 128 --out " + (dir / "data").string());
  REQUIRE(synth.exit_code == 0);
  const fs::path video = dir / "data" / "kubric_seed3.h5";
  const fs::path pred = dir / "pred" / "kubric_seed3.h5";
  REQUIRE(test::RunLt3d("--quiet lift --data " + video.string() + " --out " + pred.string()).exit_code == 0);
  auto eval_args = [&](const fs::path& out) {
    return std::vector<std::string>{"--quiet", "eval", "--gt", video.string(), "--pred", pred.string(),
                                    "--out", (out / "results.json").string(), "--bootstrap", "2000"};
  };
  const fs::path reference = dir / "reference";
  const auto start = std::chrono::steady_clock::now();
  REQUIRE(RunToEnd(eval_args(reference)) == 0);
  const auto full_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count();

  const fs::path killed = dir / "killed";
  std::mt19937 rng(9);
  // Kill moments within the first half of a full run, so each kill lands while it is busy.
  std::uniform_int_distribution<long> moment(std::max<long>(full_ms / 10, 5), std::max<long>(full_ms / 2, 10));
  std::set<pid_t> killed_pids;
  for (int attempt = 0; attempt < 6 && killed_pids.size() < 3; ++attempt) {
    const Outcome outcome = RunAndKill(eval_args(killed), std::chrono::milliseconds(moment(rng)));
    if (outcome.killed) killed_pids.insert(outcome.pid);
    for (long pid : CheckNoTruncatedOutput(killed)) CHECK(killed_pids.count(static_cast<pid_t>(pid)) == 1);
  }
  CHECK(killed_pids.size() >= 3);
  REQUIRE(RunToEnd(eval_args(killed)) == 0);
  for (long pid : CheckNoTruncatedOutput(killed)) CHECK(killed_pids.count(static_cast<pid_t>(pid)) == 1);
  const auto expected = nlohmann::json::parse(Slurp(reference / "results.json"));
  const auto actual = nlohmann::json::parse(Slurp(killed / "results.json"));
  // Same inputs, so the whole bundle (inputs, per-video values, bootstrap summaries) matches.
  CHECK(actual == expected);
  CHECK(Slurp(killed / "results_per_video.csv") == Slurp(reference / "results_per_video.csv"));
}

}  // namespace
}  // namespace lt3d
