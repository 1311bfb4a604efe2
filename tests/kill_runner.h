// Runs the lt3d binary from tests as a child process that can be killed at a chosen moment, and
// checks that an output folder holds no truncated file (AtomicFile temporaries
// "<target>.tmp.<pid>.<n>[.ext]" of killed processes may remain; readers ignore them).
#pragma once

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/hdf5_io.h"

namespace lt3d::test {

namespace fs = std::filesystem;

inline std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// Starts `lt3d ARGS` (stdout and stderr to /dev/null) and returns its pid.
inline pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<std::string> argv_strings = {LT3D_BIN};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits for a Spawn()ed process: its exit code, -1 when a signal ended it.
inline int WaitExit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Outcome {
  pid_t pid = -1;
  bool killed = false;  // false: the run ended by itself before the timer
  int exit_code = -1;
};

// Runs `lt3d ARGS` (stdout and stderr to /dev/null) and SIGKILLs it after `after` unless it
// ended before.
inline Outcome RunAndKill(const std::vector<std::string>& args, std::chrono::milliseconds after) {
  Outcome outcome;
  outcome.pid = Spawn(args);
  const auto deadline = std::chrono::steady_clock::now() + after;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(outcome.pid, &status, WNOHANG) == outcome.pid) {
      outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      return outcome;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(outcome.pid, SIGKILL);
  ::waitpid(outcome.pid, &status, 0);
  outcome.killed = WIFSIGNALED(status);
  if (WIFEXITED(status)) outcome.exit_code = WEXITSTATUS(status);
  return outcome;
}

inline int RunToEnd(const std::vector<std::string>& args) {
  return RunAndKill(args, std::chrono::hours(1)).exit_code;
}

// Checks that every output under `dir` is complete. Returns the pids of the AtomicFile
// temporaries left there.
inline std::set<long> CheckNoTruncatedOutput(const fs::path& dir) {
  // Video renders keep their extension after the suffix (the encoder picks the codec by it).
  static const std::regex kTemp(R"(.*\.tmp\.(\d+)\.(\d+)(\.[A-Za-z0-9]+)?$)");
  std::set<long> temp_pids;
  if (!fs::exists(dir)) return temp_pids;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const fs::path& path = entry.path();
    const std::string name = path.filename().string();
    INFO(path.string());
    std::smatch match;
    if (name.find(".tmp.") != std::string::npos) {
      REQUIRE(std::regex_match(name, match, kTemp));
      temp_pids.insert(std::stol(match[1].str()));
      continue;
    }
    if (!entry.is_regular_file()) continue;
    const std::string ext = path.extension().string();
    if (ext == ".h5") {
      CHECK(IsLt3dHdf5(path));
      CHECK_NOTHROW(ReadHdf5Header(path));
    } else if (ext == ".json") {
      CHECK_NOTHROW(nlohmann::json::parse(Slurp(path)));
    } else if (ext == ".csv" || ext == ".md" || ext == ".tex" || ext == ".html") {
      const std::string text = Slurp(path);
      CHECK_FALSE(text.empty());
      CHECK((text.back() == '\n' || ext == ".html"));
    } else {
      CHECK(fs::file_size(path) > 0);
    }
  }
  return temp_pids;
}

}  // namespace lt3d::test
