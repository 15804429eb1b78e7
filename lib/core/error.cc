#include "core/error.h"

#include <cstdio>
#include <cstdlib>

namespace depthgrasp {

std::string FormatLocation(const DataLocation& where) {
  std::string out = where.file.empty() ? std::string("<input>") : where.file;
  if (where.frame) out += ": frame " + std::to_string(*where.frame);
  if (where.byte_offset) out += ": byte " + std::to_string(*where.byte_offset);
  return out;
}

DataError::DataError(DataLocation where, const std::string& problem)
    : std::runtime_error(FormatLocation(where) + ": " + problem) {}

void CheckFailed(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "internal error: check '%s' failed at %s:%d\n", expr, file, line);
  std::abort();
}

}  // namespace depthgrasp
