// Shared work between processes that may run at once on a shared filesystem (the shards of
// `lt3d reproduce --shard`): a lock file made with O_CREAT|O_EXCL holding "<host> <pid>", and
// MakeOnce(), which makes an output at most once among the processes that want it at the same
// time. Outputs themselves are written atomically (core/atomic_file.h), so a reader never sees a
// half file; the lock only spares the other processes the duplicate work.
//
// A lock is stale, and taken over, when its holder ran on this host and is dead, or when its file
// was not refreshed for LockOptions::stale_seconds: a holder refreshes its lock's modification
// time every heartbeat_seconds from a thread of its own, and a waiter measures the time the
// modification time stays the same on its own clock, so hosts need no common clock. Two waiters
// that take over the same stale lock at once may both make the output; both write the same
// complete file, so the only cost is the work done twice.
#pragma once

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace lt3d {

struct LockOptions {
  double poll_seconds = 0.2;       // how often a waiter looks again
  double heartbeat_seconds = 5;    // how often a holder refreshes its lock file
  double stale_seconds = 60;       // a lock unchanged this long (on the waiter's clock) is stale
};

// Who holds a lock, as written in its file.
struct LockHolder {
  std::string host;
  long pid = 0;
  // True when the holder ran on this host and its process no longer exists.
  bool DeadOnThisHost() const;
};

class FileLock {
 public:
  // Takes the lock at `path` (its folder is created) or returns nothing when another process
  // holds it. Never waits.
  static std::unique_ptr<FileLock> TryAcquire(const std::filesystem::path& path, const LockOptions& options = {});
  ~FileLock();  // stops the heartbeat and removes the lock file
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

  const std::filesystem::path& Path() const { return path_; }

 private:
  FileLock(std::filesystem::path path, double heartbeat_seconds);
  std::filesystem::path path_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread heartbeat_;
};

// The holder named in a lock file; nothing when the file is absent or not yet written.
std::optional<LockHolder> ReadLockHolder(const std::filesystem::path& path);
// This host's name (gethostname).
std::string HostName();

// Makes an output once: returns at once (false) when done() is true (removing a lock left there by
// a holder dead on this host); otherwise takes the lock at
// `lock_path`, checks done() again and calls make() (true); while another process holds the lock,
// waits until done() becomes true (false) or the lock is released or stale (then tries again).
// make() must leave done() true (write its outputs atomically); its exceptions pass through, with
// the lock released.
bool MakeOnce(const std::filesystem::path& lock_path, const std::function<bool()>& done,
              const std::function<void()>& make, const LockOptions& options = {});

}  // namespace lt3d
