// The lt3d subcommand table. Each command lives in its own cmd_<name>.cc, which only declares
// options and calls library functions, and adds itself to the table with LT3D_REGISTER_COMMAND.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace lt3d::cli {

struct CommandEntry {
  std::string name;
  std::string summary;
  int order;  // position in `lt3d --help`
  // Declares the subcommand's options and sets its callback.
  std::function<void(CLI::App&)> setup;
};

// Every registered command, sorted by `order`.
std::vector<CommandEntry> Commands();
bool RegisterCommand(CommandEntry entry);

// Global options shared by all commands (applied before any callback runs).
struct GlobalOptions {
  bool quiet = false;
  int threads = 0;
};
GlobalOptions& Globals();

}  // namespace lt3d::cli

#define LT3D_REGISTER_COMMAND(NAME, SUMMARY, ORDER, SETUP) \
  static const bool lt3d_registered_##SETUP = ::lt3d::cli::RegisterCommand({NAME, SUMMARY, ORDER, SETUP})
