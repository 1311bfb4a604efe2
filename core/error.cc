#include "core/error.h"

#include <cstdio>
#include <cstdlib>

namespace lt3d {

void AssertionFailed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "lt3d internal error [%s:%d]: assertion '%s' failed%s%s\n", file, line, expr,
               msg.empty() ? "" : ": ", msg.c_str());
  std::abort();
}

}  // namespace lt3d
