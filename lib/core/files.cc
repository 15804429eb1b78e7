#include "core/files.h"

#include <fcntl.h>
#include <malloc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <optional>

#include "core/error.h"

namespace depthgrasp {
namespace {

std::optional<int64_t> Frame(int64_t frame) {
  return frame >= 0 ? std::optional<int64_t>(frame) : std::nullopt;
}

}  // namespace

std::string ReadFileBytes(const std::filesystem::path& path, int64_t frame) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw DataError(DataLocation(path.string(), Frame(frame)),
                    "cannot open file (missing or unreadable)");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw DataError(DataLocation(path.string(), Frame(frame)),
                    S_ISDIR(st.st_mode) ? "is a directory, expected a file" : "not a regular file");
  }
  // One read of the file's size (and on for a file that grew meanwhile).
  std::string bytes(static_cast<size_t>(st.st_size), '\0');
  size_t got = 0;
  for (;;) {
    if (got == bytes.size()) bytes.resize(bytes.size() + 4096);
    const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw DataError(DataLocation(path.string(), Frame(frame), static_cast<int64_t>(got)),
                      "read error: " + why);
    }
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  bytes.resize(got);
  return bytes;
}

void KeepFrameBuffersInHeap() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

std::filesystem::path ProgramDir() {
  char exe[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) return {};
  exe[n] = '\0';
  return std::filesystem::path(exe).parent_path();
}

}  // namespace depthgrasp
