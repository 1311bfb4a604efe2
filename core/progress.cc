#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

#include <fmt/format.h>

namespace lt3d {

namespace {
std::atomic<bool> g_quiet{false};
}

void SetQuiet(bool quiet) { g_quiet = quiet; }
bool IsQuiet() { return g_quiet; }

Progress::Progress(std::string label, long total)
    : label_(std::move(label)), total_(total), tty_(::isatty(STDERR_FILENO) != 0) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { Finish(); }

void Progress::Tick(long n) {
  const long done = done_.fetch_add(n) + n;
  std::lock_guard<std::mutex> lock(mutex_);
  Draw(done, false);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Draw(done_.load(), true);
}

void Progress::Draw(long done, bool final) {
  if (IsQuiet()) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  const double frac = total_ > 0 ? static_cast<double>(done) / total_ : 1.0;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 && total_ > done ? (total_ - done) / rate : 0.0;
  if (tty_) {
    if (!final && since_draw < 0.1) return;
    const int width = 30;
    const int filled = static_cast<int>(frac * width);
    std::string bar(filled, '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r%s [%s] %ld/%ld %.1f/s ETA %.0fs   %s", label_.c_str(), bar.c_str(), done,
                 total_, rate, eta, final ? "\n" : "");
  } else {
    const long step = total_ > 20 ? total_ / 20 : 1;
    const bool due = done - last_reported_ >= step || since_draw > 10.0;
    if (!final && !due) return;
    if (final && done == last_reported_) return;
    std::fprintf(stderr, "%s: %ld/%ld (%.0f%%) %.1fs elapsed, ETA %.0fs\n", label_.c_str(), done, total_,
                 100.0 * frac, elapsed, eta);
    last_reported_ = done;
  }
  std::fflush(stderr);
  last_draw_ = now;
}

}  // namespace lt3d
