#include "collide/stage.hpp"

#include <cstdarg>
#include <cstdio>

namespace collide {
namespace {
// Process-wide rather than per thread: a worker thread's failure reports the frame its driver is on.
char stage_text[512] = "";
}  // namespace

void set_stage(const char* format, ...) {
  va_list args;
  va_start(args, format);
  std::vsnprintf(stage_text, sizeof stage_text, format, args);
  va_end(args);
}

const char* current_stage() { return stage_text; }

}  // namespace collide
