// lt3d's error types. Known errors (bad input, missing files, malformed data) are exceptions
// whose one-line message names the file, the field and what was expected; the CLI prints the
// message and exits with code 1. Programmer errors (violated preconditions inside the library)
// use LT3D_ASSERT and abort with file:line.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace lt3d {

// Base of every error lt3d reports to a user.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A file exists but its content is not what its format requires.
class FormatError : public Error {
 public:
  using Error::Error;
};

// A file or folder cannot be opened, read, written or renamed.
class IoError : public Error {
 public:
  using Error::Error;
};

// An argument or option has a value outside its domain.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

[[noreturn]] void AssertionFailed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace lt3d

#define LT3D_ASSERT(expr)                                              \
  do {                                                                 \
    if (!(expr)) ::lt3d::AssertionFailed(#expr, __FILE__, __LINE__, ""); \
  } while (0)

#define LT3D_ASSERT_MSG(expr, ...)                                                        \
  do {                                                                                    \
    if (!(expr)) ::lt3d::AssertionFailed(#expr, __FILE__, __LINE__, fmt::format(__VA_ARGS__)); \
  } while (0)

// Throws `ErrorType` with a fmt-formatted message when `cond` is false.
#define LT3D_CHECK_INPUT(cond, ErrorType, ...)          \
  do {                                                  \
    if (!(cond)) throw ErrorType(fmt::format(__VA_ARGS__)); \
  } while (0)
