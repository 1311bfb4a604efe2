#include "core/file_lock.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "core/atomic_file.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

namespace fs = std::filesystem;

void WriteLockFile(const fs::path& path, const std::string& host, long pid) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << host << " " << pid << "\n";
}

TEST_CASE("shard lock: one holder at a time, released on destruction") {
  const fs::path dir = test::ScratchDir("shard_lock_holder");
  const fs::path path = dir / "locks" / "a.lock";
  {
    auto first = FileLock::TryAcquire(path);
    REQUIRE(first);
    CHECK_FALSE(FileLock::TryAcquire(path));
    const auto holder = ReadLockHolder(path);
    REQUIRE(holder);
    CHECK(holder->host == HostName());
    CHECK(holder->pid == static_cast<long>(::getpid()));
    CHECK_FALSE(holder->DeadOnThisHost());
  }
  CHECK_FALSE(fs::exists(path));
  CHECK(FileLock::TryAcquire(path));
}

TEST_CASE("shard lock: concurrent makers make the output once") {
  const fs::path dir = test::ScratchDir("shard_lock_once");
  const fs::path out = dir / "out.txt";
  std::atomic<int> makes{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      MakeOnce(dir / "out.lock", [&] { return fs::exists(out); },
               [&] {
                 ++makes;
                 std::this_thread::sleep_for(std::chrono::milliseconds(200));
                 WriteFileAtomic(out, "made\n");
               });
    });
  }
  for (auto& t : threads) t.join();
  // Without the lock every thread that found no output would make it (4).
  CHECK(makes == 1);
  CHECK(ReadFileBytes(out) == "made\n");
  CHECK_FALSE(fs::exists(dir / "out.lock"));
}

TEST_CASE("shard lock: a lock left by a dead process on this host is taken over at once") {
  const fs::path dir = test::ScratchDir("shard_lock_dead");
  const long dead = test::DeadPid();
  WriteLockFile(dir / "out.lock", HostName(), dead);
  REQUIRE(ReadLockHolder(dir / "out.lock")->DeadOnThisHost());
  LockOptions lo;
  lo.stale_seconds = 3600;  // staleness by age must not be what frees it
  const auto start = std::chrono::steady_clock::now();
  const bool made = MakeOnce(dir / "out.lock", [&] { return fs::exists(dir / "out.txt"); },
                             [&] { WriteFileAtomic(dir / "out.txt", "x\n"); }, lo);
  CHECK(made);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(10));
  CHECK_FALSE(fs::exists(dir / "out.lock"));
}

TEST_CASE("shard lock: another host's lock is stale only when its heartbeat stops") {
  const fs::path dir = test::ScratchDir("shard_lock_heartbeat");
  LockOptions lo;
  lo.poll_seconds = 0.02;
  lo.heartbeat_seconds = 0.05;
  lo.stale_seconds = 0.5;
  // A live holder (this process, refreshing every 0.05 s): a waiter must not take it over in 1.5 s,
  // three times the stale time; it returns false once the holder wrote the output.
  {
    auto holder = FileLock::TryAcquire(dir / "live.lock", lo);
    REQUIRE(holder);
    std::atomic<bool> made{false};
    std::atomic<bool> returned{false};
    std::thread waiter([&] {
      made = MakeOnce(dir / "live.lock", [&] { return fs::exists(dir / "live.txt"); },
                      [&] { WriteFileAtomic(dir / "live.txt", "waiter\n"); }, lo);
      returned = true;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    CHECK_FALSE(returned);
    WriteFileAtomic(dir / "live.txt", "holder\n");
    holder.reset();
    waiter.join();
    CHECK_FALSE(made);
    CHECK(ReadFileBytes(dir / "live.txt") == "holder\n");
  }
  // A lock of a host that cannot be asked (no heartbeat): taken over after the stale time.
  WriteLockFile(dir / "gone.lock", "another-host", 1);
  const auto start = std::chrono::steady_clock::now();
  CHECK(MakeOnce(dir / "gone.lock", [&] { return fs::exists(dir / "gone.txt"); },
                 [&] { WriteFileAtomic(dir / "gone.txt", "x\n"); }, lo));
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(waited >= 0.5);
  CHECK(waited < 10);
}

}  // namespace
}  // namespace lt3d
