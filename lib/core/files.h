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

// An input file opened for reads at offsets, for readers that place a file's
// parts straight into their own buffers. Errors as ReadFileBytes's.
class InputFile {
 public:
  InputFile(const std::filesystem::path& path, int64_t frame = -1);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  // The size when opened.
  int64_t size() const { return size_; }
  // Up to `n` bytes from `offset` into `dst`; fewer only at the end of the file.
  int64_t ReadAt(int64_t offset, void* dst, int64_t n) const;

 private:
  std::filesystem::path path_;
  int64_t frame_ = -1, size_ = 0;
  int fd_ = -1;
};

// Every frame allocates and frees buffers of 0.5-5 MB. glibc's main heap
// hands such blocks back to the kernel on free and faults them in again on the
// next frame (worker threads' heaps do not): this keeps them for reuse (blocks
// up to 64 MB from the heap, up to 256 MB of free memory held). For a program's
// start, or a module's load.
void KeepFrameBuffersInHeap();

// The folder of the running program (empty if the system does not say).
std::filesystem::path ProgramDir();

}  // namespace depthgrasp
