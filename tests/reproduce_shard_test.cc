// `lt3d reproduce --shard K/N` and `--merge` (README, "Sharding and Slurm"): three shards into one
// folder, with the faults a cluster brings (two shards given the same K at once, a shard killed
// mid-job and run again, a job lock and a partial file left by a dead process), merge to the
// numbers and bytes of one whole run; a merge with jobs missing names them and their shards.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/file_lock.h"
#include "tests/cli_runner.h"
#include "tests/kill_runner.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;
using test::Slurp;

// A reduced suite (3 Kubric-like videos, one 48-frame long video, one scene-flow scene; 16 jobs)
// so that a whole run takes seconds.
std::vector<std::string> Args(const fs::path& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"--quiet", "reproduce", "--out", out.string(), "--kubric-videos", "3",
                                   "--odyssey-videos", "1", "--odyssey-frames", "48", "--flyingthings-scenes", "1",
                                   "--trackers-2d", "oracle2d,klt", "--bootstrap", "50", "--no-tracker"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

std::string Joined(const std::vector<std::string>& args) {
  std::string text;
  for (const auto& a : args) text += (text.empty() ? "" : " ") + a;
  return text;
}

// Every file under dir/sub, relative to dir.
std::vector<fs::path> FilesUnder(const fs::path& dir, const std::string& sub) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir / sub)) {
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), dir));
  }
  std::sort(files.begin(), files.end());
  return files;
}

// text with every occurrence of the folder `out` replaced by "OUT".
std::string WithOut(std::string text, const fs::path& out) {
  const std::string from = out.string();
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + 3)) text.replace(at, from.size(), "OUT");
  return text;
}

// results.json without what differs between two whole runs too (time, cache flags, paths).
nlohmann::json Deterministic(nlohmann::json results) {
  results.erase("seconds");
  results.erase("stages");
  for (auto& d : results["data"]) {
    d.erase("cached");
    d.erase("path");
  }
  return results;
}

TEST_CASE("reproduce shard: three shards with faults merge to the whole run's numbers and bytes") {
  const fs::path dir = test::ScratchDir("reproduce_shard");
  const fs::path whole = dir / "whole", shared = dir / "shared";
  REQUIRE(test::RunToEnd(Args(whole)) == 0);

  // Nothing ran yet: the merge fails before writing anything, naming the jobs.
  auto merge = test::RunLt3d(Joined(Args(shared, {"--merge"})));
  CHECK(merge.exit_code == 1);
  CHECK_THAT(merge.output, Catch::Contains("16 of 16 jobs are missing") && Catch::Contains("no shard manifest"));
  CHECK_FALSE(fs::exists(shared / "results.json"));

  // Shard 0 twice at once: each job is made once, both succeed.
  const auto start = std::chrono::steady_clock::now();
  const pid_t first = test::Spawn(Args(shared, {"--shard", "0/3"}));
  const pid_t second = test::Spawn(Args(shared, {"--shard", "0/3"}));
  CHECK(test::WaitExit(first) == 0);
  CHECK(test::WaitExit(second) == 0);
  const auto shard_ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count();
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(shared / "shards.json"));
  REQUIRE(manifest.at("num_shards") == 3);
  REQUIRE(manifest.at("jobs").size() == 16);
  std::set<int> owners;
  for (const auto& j : manifest.at("jobs")) owners.insert(j.at("shard").get<int>());
  CHECK(owners == std::set<int>{0, 1, 2});

  // Shards 1 and 2 missing: the merge names their jobs and shards, none of shard 0.
  merge = test::RunLt3d(Joined(Args(shared, {"--merge"})));
  CHECK(merge.exit_code == 1);
  CHECK_THAT(merge.output, Catch::Contains("(shard 1/3)") && Catch::Contains("(shard 2/3)") &&
                               Catch::Contains("rerun shards 1, 2 of 3"));
  CHECK_THAT(merge.output, !Catch::Contains("(shard 0/3)"));
  CHECK_FALSE(fs::exists(shared / "results.json"));

  // Shard 1 killed mid-run (at a fraction of shard 0's time, earlier until a kill lands), then run again.
  std::set<long> dead_pids;
  for (long after = std::max<long>(shard_ms / 3, 30); after >= 5 && dead_pids.empty(); after /= 2) {
    const test::Outcome outcome = test::RunAndKill(Args(shared, {"--shard", "1/3"}), std::chrono::milliseconds(after));
    if (outcome.killed) dead_pids.insert(outcome.pid);
  }
  CHECK(dead_pids.size() == 1);
  for (long pid : test::CheckNoTruncatedOutput(shared)) CHECK(dead_pids.count(pid) == 1);
  CHECK(test::RunToEnd(Args(shared, {"--shard", "1/3"})) == 0);

  // A job of shard 2 left by a dead process: its lock and a partial temporary of its output.
  std::string job_id;
  for (const auto& j : manifest.at("jobs")) {
    const std::string id = j.at("id").get<std::string>();
    if (j.at("shard") == 2 && id.rfind("static/", 0) == 0) job_id = id;
  }
  REQUIRE_FALSE(job_id.empty());
  const long dead = test::DeadPid();
  dead_pids.insert(dead);
  const fs::path lock = shared / "locks" / "jobs" / (job_id + ".lock");
  fs::create_directories(lock.parent_path());
  std::ofstream(lock) << HostName() << " " << dead << "\n";
  const std::string video = job_id.substr(job_id.find('/') + 1);  // role/video
  const fs::path target = shared / "predictions" / "static" / (video + ".h5");
  fs::create_directories(target.parent_path());
  const std::string bytes = Slurp(whole / "predictions" / "static" / (video + ".h5"));
  const fs::path partial = target.string() + ".tmp." + std::to_string(dead) + ".0";
  std::ofstream(partial, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  // The stale lock is taken over at once (its holder is dead on this host), not after a wait.
  const test::Outcome shard2 = test::RunAndKill(Args(shared, {"--shard", "2/3"}), std::chrono::seconds(120));
  CHECK_FALSE(shard2.killed);
  CHECK(shard2.exit_code == 0);
  CHECK(fs::exists(target));
  CHECK_FALSE(fs::exists(lock));
  CHECK_FALSE(fs::exists(partial));  // removed under the job's lock

  REQUIRE(test::RunToEnd(Args(shared, {"--merge"})) == 0);
  for (long pid : test::CheckNoTruncatedOutput(shared)) CHECK(dead_pids.count(pid) == 1);
  // No lock is left behind.
  for (const auto& entry : fs::recursive_directory_iterator(shared / "locks")) CHECK_FALSE(entry.is_regular_file());

  // Zero tolerance: every number equal.
  std::ofstream(dir / "zero.json") << R"({"default": {"abs": 0}})";
  const auto compared = test::RunLt3d("compare " + (whole / "results.json").string() + " " +
                                      (shared / "results.json").string() + " --tolerance " + (dir / "zero.json").string());
  INFO(compared.output);
  CHECK(compared.exit_code == 0);
  CHECK(Deterministic(nlohmann::json::parse(Slurp(shared / "results.json"))) ==
        Deterministic(nlohmann::json::parse(Slurp(whole / "results.json"))));
  // The same prediction files, byte for byte (lt3d's HDF5 files hold no modification times).
  const auto predictions = FilesUnder(whole, "predictions");
  CHECK(FilesUnder(shared, "predictions") == predictions);
  REQUIRE_FALSE(predictions.empty());
  for (const auto& f : predictions) {
    INFO(f.string());
    CHECK(Slurp(shared / f) == Slurp(whole / f));
  }
  // The deterministic files byte for byte: per-video CSV, tables, metric bundles (these name
  // their input files, so each run's folder is replaced by OUT first).
  std::vector<fs::path> files = {"results_per_video.csv", "tables.md"};
  for (const char* sub : {"tables", "metrics"}) {
    const auto in_whole = FilesUnder(whole, sub);
    CHECK(FilesUnder(shared, sub) == in_whole);
    files.insert(files.end(), in_whole.begin(), in_whole.end());
  }
  for (const auto& f : files) {
    INFO(f.string());
    CHECK(WithOut(Slurp(shared / f), shared) == WithOut(Slurp(whole / f), whole));
  }
}

TEST_CASE("reproduce shard: bad shard options fail with one line") {
  const fs::path dir = test::ScratchDir("reproduce_shard_options");
  auto r = test::RunLt3d(Joined(Args(dir, {"--shard", "2/2"})));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("expected K/N with 0 <= K < N"));
  r = test::RunLt3d(Joined(Args(dir, {"--shard", "0/2", "--merge"})));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("not both"));
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  r = test::RunLt3d(Joined(Args(dir, {"--shard", "auto"})));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set"));
  CHECK_FALSE(fs::exists(dir / "data"));
}

}  // namespace
}  // namespace lt3d
