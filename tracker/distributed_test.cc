// Tests of data-parallel training: the placement read from torchrun-style and Slurm variables, two
// real `lt3d train` processes on 127.0.0.1 against one process with their global batch, and ranks
// that die or stop answering.
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

// LibTorch first: c10 defines its own CHECK (an abort, not a Catch assertion), and Catch's must win.
#include <torch/torch.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "tracker/distributed.h"
#include "tracker/test_nets.h"

extern char** environ;

namespace lt3d::tracker {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

DistributedEnv FromEnv(const std::map<std::string, std::string>& vars) {
  return ReadDistributedEnv([&](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

// A TCP port on 127.0.0.1 that was free a moment ago (bound to port 0, then released).
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0);
  socklen_t length = sizeof(address);
  REQUIRE(::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0);
  ::close(fd);
  return ntohs(address.sin_port);
}

// `lt3d -j 1 ARGS` as rank `rank` of `world` (RANK/WORLD_SIZE/MASTER_ADDR/MASTER_PORT), its
// stdout and stderr into `log`. Returns the pid.
pid_t SpawnRank(int rank, int world, int port, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> env_strings = {"RANK=" + std::to_string(rank), "WORLD_SIZE=" + std::to_string(world),
                                          "MASTER_ADDR=127.0.0.1", "MASTER_PORT=" + std::to_string(port)};
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    if (name != "RANK" && name != "WORLD_SIZE" && name != "MASTER_ADDR" && name != "MASTER_PORT") env_strings.push_back(entry);
  }
  std::vector<std::string> argv_strings = {LT3D_BIN, "-j", "1"};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv, envp;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  for (std::string& s : env_strings) envp.push_back(s.data());
  argv.push_back(nullptr);
  envp.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  return pid;
}

// Waits for `pid` up to `limit`; returns its exit code, or -1 after killing it when it ran over
// (or died of a signal).
int WaitFor(pid_t pid, std::chrono::seconds limit) {
  const auto deadline = Clock::now() + limit;
  int status = 0;
  while (Clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

// Waits up to `limit` for `text` to appear in the file at `path`.
bool WaitForText(const fs::path& path, const std::string& text, std::chrono::seconds limit) {
  const auto deadline = Clock::now() + limit;
  while (Clock::now() < deadline) {
    if (fs::exists(path) && ReadFileBytes(path).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The largest |a - b| over every parameter, relative to the largest |b - initial| (the size of
// what training changed).
double RelativeDistance(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b,
                        const std::vector<torch::Tensor>& initial) {
  REQUIRE(a.size() == b.size());
  REQUIRE(b.size() == initial.size());
  double diff = 0, moved = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    diff = std::max(diff, (a[i] - b[i]).abs().max().item<double>());
    moved = std::max(moved, (b[i] - initial[i]).abs().max().item<double>());
  }
  REQUIRE(moved > 0);
  return diff / moved;
}

std::vector<std::string> TrainArgs(const fs::path& config, const fs::path& out, int steps, int timeout_s) {
  return {"train", "--config", config.string(), "--out", out.string(), "--steps", std::to_string(steps),
          "--val-scenes", "0", "--log-every", "1", "--dist-timeout", std::to_string(timeout_s)};
}

// The tiny config with a global batch of `batch`, written to DIR/tiny.json.
fs::path TinyConfigFile(const fs::path& dir, int batch) {
  TrainOptions options = test::TinyOptions(dir, "sceneflow", 0);
  options.config.batch = batch;
  fs::create_directories(dir);
  const fs::path path = dir / "tiny.json";
  WriteFileAtomic(path, options.config.ToJson().dump(2) + "\n");
  return path;
}

// Two ranks training `config` for ever into DIR/NAME (logs DIR/rank0.log, DIR/rank1.log), once
// rank 0 has logged step 2 (so both are past the rendezvous and in step 3's collectives).
struct RunningPair {
  pid_t rank0 = -1, rank1 = -1;
  bool started = false;
};
RunningPair StartTwoRanks(const fs::path& config, const fs::path& dir, const std::string& name, int timeout_s) {
  const int port = FreePort();
  RunningPair pair;
  pair.rank0 = SpawnRank(0, 2, port, TrainArgs(config, dir / name, 100000, timeout_s), dir / "rank0.log");
  pair.rank1 = SpawnRank(1, 2, port, TrainArgs(config, dir / name, 100000, timeout_s), dir / "rank1.log");
  pair.started = WaitForText(dir / "rank0.log", "step 2/", std::chrono::seconds(60));
  return pair;
}

}  // namespace

TEST_CASE("distributed_placement_from_torchrun_and_slurm_variables", "[tracker][distributed]") {
  CHECK_FALSE(FromEnv({}).Active());
  CHECK_FALSE(FromEnv({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "4"}}).Active());  // a batch script, no srun task
  const DistributedEnv torchrun =
      FromEnv({{"RANK", "1"}, {"WORLD_SIZE", "3"}, {"MASTER_ADDR", "10.0.0.7"}, {"MASTER_PORT", "29501"}});
  CHECK(torchrun.Active());
  CHECK(torchrun.rank == 1);
  CHECK(torchrun.world_size == 3);
  CHECK(torchrun.master_addr == "10.0.0.7");
  CHECK(torchrun.master_port == 29501);
  CHECK(torchrun.source == "torchrun");
  CHECK_FALSE(FromEnv({{"RANK", "0"}, {"WORLD_SIZE", "1"}}).Active());
  CHECK_THROWS_AS(FromEnv({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "29501"}}), InvalidArgument);
  CHECK_THROWS_AS(FromEnv({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}),
                  InvalidArgument);
  CHECK_THROWS_AS(FromEnv({{"RANK", "x"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}),
                  InvalidArgument);

  std::map<std::string, std::string> slurm = {{"SLURM_STEP_ID", "0"},
                                              {"SLURM_PROCID", "3"},
                                              {"SLURM_NTASKS", "8"},
                                              {"SLURM_JOB_ID", "123456"},
                                              {"SLURM_JOB_NODELIST", "gpu[07-08],cpu1"}};
  DistributedEnv env = FromEnv(slurm);
  CHECK(env.source == "slurm");
  CHECK(env.rank == 3);
  CHECK(env.world_size == 8);
  CHECK(env.master_addr == "gpu07");
  CHECK(env.master_port == kSlurmPortBase + 123456 % kSlurmPortSpread);
  slurm["SLURM_STEP_NODELIST"] = "gpu08";  // the step's nodes, where srun puts task 0, come first
  slurm["MASTER_PORT"] = "4000";
  env = FromEnv(slurm);
  CHECK(env.master_addr == "gpu08");
  CHECK(env.master_port == 4000);
  slurm["MASTER_ADDR"] = "head";
  CHECK(FromEnv(slurm).master_addr == "head");

  CHECK(FirstSlurmHost("node1") == "node1");
  CHECK(FirstSlurmHost("a,b") == "a");
  CHECK(FirstSlurmHost("node[003-005,9]") == "node003");
  CHECK(FirstSlurmHost("node[9,3-5]") == "node9");
  CHECK(FirstSlurmHost("rack[2-3]-n[10-11]-ib,x") == "rack2-n10-ib");
  CHECK_THROWS_AS(FirstSlurmHost(""), InvalidArgument);
  CHECK_THROWS_AS(FirstSlurmHost("node[1-2"), InvalidArgument);
  CHECK_THROWS_AS(FirstSlurmHost("node1-2]"), InvalidArgument);
}

TEST_CASE("distributed_training_options_are_checked", "[tracker][distributed]") {
  const fs::path dir = test::Scratch("dist_checks");
  TrainOptions options = test::TinyOptions(dir, "sceneflow", 1);
  options.distributed = FromEnv({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "127.0.0.1"}, {"MASTER_PORT", "1"}});
  options.device = "cuda";
  CHECK_THROWS_WITH(Train(options), Catch::Contains("runs on the CPU with ProcessGroupGloo"));
  options.device = "cpu";
  options.dist_timeout_s = 0;
  CHECK_THROWS_AS(Train(options), InvalidArgument);
  CHECK_FALSE(fs::exists(dir));  // refused before anything is written
}

TEST_CASE("distributed_two_ranks_of_batch_2_train_as_one_rank_of_batch_4", "[tracker][distributed]") {
  SetNumThreads(1);
  const fs::path dir = test::Scratch("dist_equal");
  constexpr int kSteps = 3;
  const fs::path config = TinyConfigFile(dir, 4);
  const int port = FreePort();
  std::vector<pid_t> pids;
  for (int rank = 0; rank < 2; ++rank) {
    pids.push_back(SpawnRank(rank, 2, port, TrainArgs(config, dir / "two", kSteps, 60),
                             dir / ("rank" + std::to_string(rank) + ".log")));
  }
  for (int rank = 0; rank < 2; ++rank) {
    const int code = WaitFor(pids[rank], std::chrono::seconds(120));
    INFO("rank " << rank << ": " << ReadFileBytes(dir / ("rank" + std::to_string(rank) + ".log")));
    REQUIRE(code == 0);
  }
  // One process with the same global batch, and the nearest wrong answers: one process with one
  // rank's batch (2: what a rank alone would train on if the batch were per rank, or without the
  // all-reduce), and the right batch one step short.
  TrainOptions one = test::TinyOptions(dir / "one", "sceneflow", kSteps);
  one.config.batch = 4;
  Train(one);
  TrainOptions half = test::TinyOptions(dir / "half", "sceneflow", kSteps);
  half.config.batch = 2;
  Train(half);
  TrainOptions short_run = one;
  short_run.out_dir = dir / "short";
  short_run.steps = kSteps - 1;
  Train(short_run);
  TrainOptions untrained = one;
  untrained.out_dir = dir / "untrained";
  untrained.steps = 0;
  Train(untrained);

  const auto initial = test::Weights(dir / "untrained" / "sceneflow.pt");
  const auto reference = test::Weights(dir / "one" / "sceneflow.pt");
  const double two = RelativeDistance(test::Weights(dir / "two" / "sceneflow.pt"), reference, initial);
  const double wrong_half = RelativeDistance(test::Weights(dir / "half" / "sceneflow.pt"), reference, initial);
  const double wrong_short = RelativeDistance(test::Weights(dir / "short" / "sceneflow.pt"), reference, initial);
  INFO("2 ranks " << two << ", batch 2 " << wrong_half << ", a step short " << wrong_short
                  << " (largest parameter difference / largest change by training)");
  // The two runs add the same per-sample gradients in another order ((g0 + g2) + (g1 + g3) against
  // ((g0 + g1) + g2) + g3), so they differ by float rounding, which Adam's first steps (about
  // lr * sign(g)) can magnify only where a gradient is near zero. Measured (3 steps, 1 thread per
  // process): 2e-5 for 2 ranks; the wrong answers 1.88 (batch 2) and 0.33 (a step short). The bound
  // 1e-3 sits 50x above the first and 330x below the nearest wrong one.
  CHECK(two < 1e-3);
  CHECK(wrong_half > 0.1);
  CHECK(wrong_short > 0.1);

  // --resume on 2 ranks from the one-process run a step short: every rank loads its weights, Adam
  // state and step, and the last step brings it to the 2-rank (and the 1-process) result.
  fs::copy(dir / "short", dir / "resumed", fs::copy_options::recursive);
  std::vector<std::string> resume_args = TrainArgs(config, dir / "resumed", kSteps, 60);
  resume_args.push_back("--resume");
  const int resume_port = FreePort();
  pids = {SpawnRank(0, 2, resume_port, resume_args, dir / "resume0.log"),
          SpawnRank(1, 2, resume_port, resume_args, dir / "resume1.log")};
  for (int rank = 0; rank < 2; ++rank) {
    const int code = WaitFor(pids[rank], std::chrono::seconds(120));
    INFO("rank " << rank << ": " << ReadFileBytes(dir / ("resume" + std::to_string(rank) + ".log")));
    REQUIRE(code == 0);
  }
  const double resumed = RelativeDistance(test::Weights(dir / "resumed" / "sceneflow.pt"), reference, initial);
  INFO("resumed on 2 ranks " << resumed);
  CHECK(resumed < 1e-3);  // measured: 2e-5, as the 2-rank run; a step missing would be 0.33 (above)
  CHECK(test::ReadJson(dir / "resumed" / "sceneflow.json").at("step") == kSteps);
  CHECK(test::ReadJson(dir / "resumed" / "train_log.json").at("sceneflow").size() == kSteps);

  const nlohmann::json sidecar = test::ReadJson(dir / "two" / "sceneflow.json");
  CHECK(sidecar.at("step") == kSteps);
  CHECK(sidecar.at("world_size") == 2);
  const nlohmann::json log_two = test::ReadJson(dir / "two" / "train_log.json").at("sceneflow");
  const nlohmann::json log_one = test::ReadJson(dir / "one" / "train_log.json").at("sceneflow");
  REQUIRE(log_two.size() == kSteps);
  for (int i = 0; i < kSteps; ++i) {
    // The logged loss is the mean over the global batch, summed over the ranks.
    CHECK(log_two[i].at("loss").get<double>() == Approx(log_one[i].at("loss").get<double>()).epsilon(1e-4));
  }
  fs::remove_all(dir);
}

TEST_CASE("distributed_a_rank_that_dies_or_hangs_fails_the_other_within_the_timeout", "[tracker][distributed]") {
  const fs::path dir = test::Scratch("dist_dead");
  const fs::path config = TinyConfigFile(dir, 2);
  constexpr int kTimeout = 3;
  const std::string timeout_text = "within --dist-timeout " + std::to_string(kTimeout) + " s";

  SECTION("a rank killed mid-training") {
    const RunningPair pair = StartTwoRanks(config, dir, "killed", kTimeout);
    ::kill(pair.rank1, SIGKILL);
    ::waitpid(pair.rank1, nullptr, 0);
    const auto killed_at = Clock::now();
    const int code = WaitFor(pair.rank0, std::chrono::seconds(kTimeout + 30));
    const double seconds = std::chrono::duration<double>(Clock::now() - killed_at).count();
    const std::string log = ReadFileBytes(dir / "rank0.log");
    INFO(log);
    REQUIRE(pair.started);
    CHECK(code == 1);
    CHECK(log.find("lt3d: error: train: rank 0 of 2: ") != std::string::npos);
    CHECK(log.find("rank 1 died or did not answer " + timeout_text) != std::string::npos);
    CHECK(seconds < kTimeout + 10);
  }
  SECTION("a rank that stops answering (SIGSTOP)") {
    const RunningPair pair = StartTwoRanks(config, dir, "stopped", kTimeout);
    ::kill(pair.rank1, SIGSTOP);
    const auto stopped_at = Clock::now();
    const int code = WaitFor(pair.rank0, std::chrono::seconds(kTimeout + 30));
    const double seconds = std::chrono::duration<double>(Clock::now() - stopped_at).count();
    ::kill(pair.rank1, SIGKILL);
    ::waitpid(pair.rank1, nullptr, 0);
    const std::string log = ReadFileBytes(dir / "rank0.log");
    INFO(log);
    REQUIRE(pair.started);
    CHECK(code == 1);
    CHECK(log.find("rank 1 died or did not answer " + timeout_text) != std::string::npos);
    // The collective waits out the timeout, then fails (a live but silent peer closes nothing).
    CHECK(seconds > kTimeout - 1);
    CHECK(seconds < kTimeout + 10);
  }
  SECTION("a rank whose peer never starts") {
    const int port = FreePort();
    const auto start = Clock::now();
    const pid_t rank0 = SpawnRank(0, 2, port, TrainArgs(config, dir / "alone", 1, kTimeout), dir / "rank0.log");
    const int code = WaitFor(rank0, std::chrono::seconds(kTimeout + 30));
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    const std::string log = ReadFileBytes(dir / "rank0.log");
    INFO(log);
    CHECK(code == 1);
    CHECK(log.find("lt3d: error: train: rank 0 of 2: the rendezvous at 127.0.0.1:" + std::to_string(port)) !=
          std::string::npos);
    CHECK(log.find(timeout_text) != std::string::npos);
    CHECK(seconds < kTimeout + 10);
    CHECK_FALSE(fs::exists(dir / "alone" / "config.json"));  // nothing written before the group formed
  }
  fs::remove_all(dir);
}

}  // namespace lt3d::tracker
