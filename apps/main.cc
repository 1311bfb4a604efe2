// lt3d: one binary, subcommands from the table in commands.cc. Known errors print one line and
// exit 1; usage errors exit 2.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/progress.h"

#ifndef LT3D_VERSION
#define LT3D_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  using namespace lt3d::cli;
  CLI::App app{"lt3d: long-term 3D point tracking toolkit and benchmark harness"};
  app.set_version_flag("--version", std::string("lt3d ") + LT3D_VERSION);
  app.require_subcommand(1);
  app.add_flag("-q,--quiet", Globals().quiet, "No progress output");
  app.add_option("-j,--threads", Globals().threads, "Worker threads (0 = all cores)");
  app.parse_complete_callback([] {
    lt3d::SetQuiet(Globals().quiet);
    lt3d::SetNumThreads(Globals().threads);
  });
  for (const auto& cmd : Commands()) {
    CLI::App* sub = app.add_subcommand(cmd.name, cmd.summary);
    cmd.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const lt3d::Error& e) {
    std::fprintf(stderr, "lt3d: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lt3d: unexpected error: %s\n", e.what());
    return 3;
  }
  return 0;
}
