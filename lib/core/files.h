// Reading a whole input file, with every failure a located DataError: a
// missing file, a directory or other non-regular file where a file is
// expected, or a read error, never a std::ios or std::filesystem exception.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace depthgrasp {

// The file's bytes; `frame` (-1 for none) is named in errors.
std::string ReadFileBytes(const std::filesystem::path& path, int64_t frame = -1);

}  // namespace depthgrasp
