#include "core/atomic_file.h"

#include <catch2/catch.hpp>

#include "core/error.h"
#include "tests/test_util.h"

namespace lt3d {
namespace {

TEST_CASE("atomic files appear only on commit and leave nothing behind otherwise") {
  auto dir = test::ScratchDir("atomic_file");
  auto target = dir / "out.bin";
  {
    AtomicFile file(target);
    WriteFileAtomic(file.TempPath(), "partial");
    CHECK_FALSE(std::filesystem::exists(target));
  }
  CHECK_FALSE(std::filesystem::exists(target));
  CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()) == 0);
  WriteFileAtomic(target, "hello");
  CHECK(ReadFileBytes(target) == "hello");
  CHECK_THROWS_AS(ReadFileBytes(dir / "missing.bin"), IoError);
  CHECK_THROWS_WITH(ReadFileBytes(dir), Catch::Contains("is a folder"));
}

}  // namespace
}  // namespace lt3d
