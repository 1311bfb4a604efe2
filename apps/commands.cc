#include "apps/commands.h"

#include <algorithm>

namespace lt3d::cli {

namespace {
std::vector<CommandEntry>& Table() {
  static std::vector<CommandEntry> table;
  return table;
}
}  // namespace

bool RegisterCommand(CommandEntry entry) {
  Table().push_back(std::move(entry));
  return true;
}

std::vector<CommandEntry> Commands() {
  std::vector<CommandEntry> sorted = Table();
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const CommandEntry& a, const CommandEntry& b) { return a.order < b.order; });
  return sorted;
}

GlobalOptions& Globals() {
  static GlobalOptions options;
  return options;
}

}  // namespace lt3d::cli
