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

// Every frame allocates and frees buffers of 0.5-5 MB. glibc's main heap
// hands such blocks back to the kernel on free and faults them in again on the
// next frame (worker threads' heaps do not): this keeps them for reuse (blocks
// up to 64 MB from the heap, up to 256 MB of free memory held). For a program's
// start, or a module's load.
void KeepFrameBuffersInHeap();

// The folder of the running program (empty if the system does not say).
std::filesystem::path ProgramDir();

}  // namespace depthgrasp
