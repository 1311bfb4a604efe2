// Progress reporting for long work: a bar with rate and ETA on a TTY, plain lines (one per
// ~5% or 10 s) when stderr is not a terminal, nothing in quiet mode. Thread-safe Tick().
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace lt3d {

// Process-wide verbosity (the CLI's --quiet sets it).
void SetQuiet(bool quiet);
bool IsQuiet();

class Progress {
 public:
  Progress(std::string label, long total);
  ~Progress();
  void Tick(long n = 1);
  void Finish();

 private:
  void Draw(long done, bool final);
  std::string label_;
  long total_;
  std::atomic<long> done_{0};
  std::mutex mutex_;
  bool tty_;
  bool finished_ = false;
  long last_reported_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace lt3d
