// The I/O floor of a convert run, for benchmarks/convert_scaling.sh: reads
// every depth frame of a recording (one read() of each file) and writes as
// many files of the output's size (one write() each, as convert's organised
// PCD does) into a new folder, in one process, doing nothing else. Each file's
// bytes differ (a word per page changes per file): on this VM pages with the
// same content, or zeros, are written several times slower, and clouds never
// repeat.
//
//     io_floor RECORDING OUT_DIR FILE_BYTES
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: io_floor RECORDING OUT_DIR FILE_BYTES\n");
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path rec = argv[1], out = argv[2];
  const size_t size = std::strtoull(argv[3], nullptr, 10);
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(rec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("d-", 0) == 0 && e.path().extension() == ".pgm") frames.push_back(e.path());
  }
  std::sort(frames.begin(), frames.end());
  fs::create_directories(out);
  std::vector<uint64_t> block((size + 7) / 8);
  uint64_t x = 0x9E3779B97F4A7C15ull;
  for (uint64_t& w : block) w = (x ^= x << 13, x ^= x >> 7, x ^= x << 17);
  std::vector<char> input;
  for (size_t i = 0; i < frames.size(); ++i) {
    const int in = ::open(frames[i].c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) return 1;
    input.resize(fs::file_size(frames[i]));
    if (::read(in, input.data(), input.size()) < 0) return 1;
    ::close(in);
    for (size_t w = 0; w < block.size(); w += 512) block[w] += i + 1;  // a word per 4 KB page
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06zu.pcd", i);
    const int fd = ::open((out / name).c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return 1;
    const char* p = reinterpret_cast<const char*>(block.data());
    for (size_t left = size; left > 0;) {
      const ssize_t n = ::write(fd, p, left);
      if (n <= 0) return 1;
      p += n, left -= static_cast<size_t>(n);
    }
    if (::close(fd) != 0) return 1;
  }
  return 0;
}
