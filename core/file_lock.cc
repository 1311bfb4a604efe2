#include "core/file_lock.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"

namespace lt3d {
namespace fs = std::filesystem;

std::string HostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof(name) - 1) != 0) return "unknown-host";
  return name;
}

bool LockHolder::DeadOnThisHost() const {
  if (host != HostName() || pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

std::optional<LockHolder> ReadLockHolder(const fs::path& path) {
  std::ifstream in(path);
  LockHolder holder;
  if (!in || !(in >> holder.host >> holder.pid)) return std::nullopt;
  return holder;
}

FileLock::FileLock(fs::path path, double heartbeat_seconds) : path_(std::move(path)) {
  const auto period = std::chrono::duration<double>(heartbeat_seconds);
  heartbeat_ = std::thread([this, period] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period, [this] { return stop_; })) {
      std::error_code ec;
      fs::last_write_time(path_, fs::file_time_type::clock::now(), ec);
    }
  });
}

FileLock::~FileLock() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  heartbeat_.join();
  std::error_code ec;
  fs::remove(path_, ec);
}

std::unique_ptr<FileLock> FileLock::TryAcquire(const fs::path& path, const LockOptions& options) {
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return nullptr;
    throw IoError(fmt::format("{}: cannot create the lock file ({})", path.string(), std::strerror(errno)));
  }
  const std::string text = fmt::format("{} {}\n", HostName(), static_cast<long>(::getpid()));
  const bool written = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  if (!written) {
    fs::remove(path, ec);
    throw IoError(fmt::format("{}: cannot write the lock file", path.string()));
  }
  return std::unique_ptr<FileLock>(new FileLock(path, options.heartbeat_seconds));
}

bool MakeOnce(const fs::path& lock_path, const std::function<bool()>& done, const std::function<void()>& make,
              const LockOptions& options) {
  using Clock = std::chrono::steady_clock;
  std::optional<fs::file_time_type> seen_mtime;
  Clock::time_point seen_since = Clock::now();
  if (done()) {
    // A lock a killed holder left after its output was complete is cleared by the next caller.
    std::error_code ec;
    const std::optional<LockHolder> holder = ReadLockHolder(lock_path);
    if (holder && holder->DeadOnThisHost()) fs::remove(lock_path, ec);
    return false;
  }
  while (true) {
    if (done()) return false;
    if (auto lock = FileLock::TryAcquire(lock_path, options)) {
      if (done()) return false;
      make();
      return true;
    }
    // Held by another process: wait for the output, the release, or staleness.
    std::error_code ec;
    const fs::file_time_type mtime = fs::last_write_time(lock_path, ec);
    if (ec) continue;  // released just now
    if (!seen_mtime || *seen_mtime != mtime) {
      seen_mtime = mtime;
      seen_since = Clock::now();
    }
    const std::optional<LockHolder> holder = ReadLockHolder(lock_path);
    const double unchanged = std::chrono::duration<double>(Clock::now() - seen_since).count();
    if ((holder && holder->DeadOnThisHost()) || unchanged > options.stale_seconds) {
      fs::remove(lock_path, ec);
      seen_mtime.reset();
      continue;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(options.poll_seconds));
  }
}

}  // namespace lt3d
