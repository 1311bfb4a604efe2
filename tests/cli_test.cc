#include <catch2/catch.hpp>

#include "tests/cli_runner.h"

namespace lt3d {
namespace {

using test::RunLt3d;

TEST_CASE("lt3d --version and --help work and list the commands") {
  auto version = RunLt3d("--version");
  CHECK(version.exit_code == 0);
  CHECK(version.output.find("lt3d ") != std::string::npos);
  auto help = RunLt3d("--help");
  CHECK(help.exit_code == 0);
  for (const char* cmd : {"reproduce", "synth", "info"}) {
    INFO(cmd);
    CHECK(help.output.find(cmd) != std::string::npos);
  }
}

TEST_CASE("usage errors exit 2, known errors exit 1 with one line") {
  CHECK(RunLt3d("").exit_code == 2);
  CHECK(RunLt3d("no-such-command").exit_code == 2);
  CHECK(RunLt3d("info").exit_code == 2);
  auto missing = RunLt3d("info /nonexistent/file.h5");
  CHECK(missing.exit_code == 1);
  CHECK(missing.output.find("/nonexistent/file.h5") != std::string::npos);
  CHECK(missing.output.find("lt3d: error:") == 0);
}

}  // namespace
}  // namespace lt3d
