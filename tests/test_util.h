// Helpers shared by the test suites: paths of the shared data and scratch folders.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace lt3d::test {

// ../shared as seen from the repository root (set by CMake).
inline std::filesystem::path SharedDir() { return std::filesystem::path(LT3D_SHARED_DIR); }

// A fresh, empty scratch directory under the build tree, unique per name.
inline std::filesystem::path ScratchDir(const std::string& name) {
  auto dir = std::filesystem::path(LT3D_BINARY_DIR) / "test_scratch" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A pid that existed and is gone: a child that exited and was reaped.
inline long DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

}  // namespace lt3d::test
