// Shared test helpers: temporary folders, the shared real datasets, tolerances.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <string>

#include <poll.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <opencv2/core.hpp>
#include <thread>
#include <vector>

namespace depthgrasp::test {

// A fresh folder removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("depthgrasp-test-" + std::to_string(rd()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// ../shared/datasets beside the project (or $DEPTHGRASP_DATASETS).
inline std::filesystem::path DatasetsRoot() {
  if (const char* env = std::getenv("DEPTHGRASP_DATASETS")) return env;
  return std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / ".." / "shared" / "datasets";
}

// Skips the test with a message when the dataset is absent.
#define DG_REQUIRE_DATASET(var, name)                                            \
  const std::filesystem::path var = ::depthgrasp::test::DatasetsRoot() / (name); \
  if (!std::filesystem::exists(var))                                             \
  GTEST_SKIP() << "dataset " << var << " is absent (see ../shared/datasets)"

// Accuracy acceptance tests over large renderings or real capture sets run in the
// Release suite only: under the sanitizers they take minutes, and lighter tests
// run the same code there.
#ifdef DEPTHGRASP_SANITIZED
#define DG_RELEASE_ONLY() GTEST_SKIP() << "an accuracy acceptance test: run in the Release suite"
#else
#define DG_RELEASE_ONLY() static_cast<void>(0)
#endif

// A random 640x480 raw frame with codes in [lo, hi] and some no-depth pixels.
inline cv::Mat1w RandomRaw(uint32_t seed, int lo = 300, int hi = 1100, double hole_share = 0.1) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> code(lo, hi);
  std::uniform_real_distribution<double> u(0, 1);
  cv::Mat1w m(480, 640);
  for (int i = 0; i < m.rows * m.cols; ++i)
    m(i) = u(rng) < hole_share ? 2047 : static_cast<uint16_t>(code(rng));
  return m;
}

inline bool SameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// Expects |a - b| <= tol for every component, NaN matching NaN.
inline void ExpectPointsNear(const cv::Mat3f& a, const cv::Mat3f& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  int64_t bad = 0;
  for (int i = 0; i < a.rows * a.cols; ++i)
    for (int k = 0; k < 3; ++k) {
      const float x = a(i)[k], y = b(i)[k];
      const bool ok = (std::isnan(x) && std::isnan(y)) || std::abs(x - y) <= tol;
      if (!ok && bad++ < 5)
        ADD_FAILURE() << "pixel " << i << " component " << k << ": " << x << " vs " << y;
    }
  EXPECT_EQ(bad, 0);
}

// Expects `fn` to throw an exception of type E whose message contains every `parts` entry.
template <typename E, typename Fn>
void ExpectThrowWith(Fn&& fn, std::initializer_list<std::string> parts) {
  try {
    fn();
    ADD_FAILURE() << "no exception thrown";
  } catch (const E& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message is not one line: " << what;
    for (const auto& p : parts)
      EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' missing from: " << what;
  }
}

// Debian's fakenect library: a libfreenect.so that plays a fakenect folder.
inline constexpr const char* kFakenectLib = "/usr/lib/x86_64-linux-gnu/fakenect";
inline bool HaveFakenect() {
  return std::string(FAKENECT_DUMP_TOOL).size() > 0 &&  // built without live mode: no playback tool
         std::filesystem::exists(std::string(kFakenectLib) + "/libfreenect.so.0.5");
}

// Plays `recording` through fakenect's libfreenect_sync into the dump tool;
// returns device timestamp -> frame for the first `frames` frames.
inline std::map<uint32_t, cv::Mat1w> Replay(const std::filesystem::path& recording, int frames,
                                            const TempDir& dir) {
  const auto out = dir / "dump.bin";
  const std::string cmd = std::string("LD_LIBRARY_PATH=") + kFakenectLib + " FAKENECT_PATH='" +
                          recording.string() + "' timeout 60 '" + FAKENECT_DUMP_TOOL + "' " +
                          std::to_string(frames) + " '" + out.string() + "' > '" +
                          (dir / "log.txt").string() + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::map<uint32_t, cv::Mat1w> got;
  std::ifstream in(out, std::ios::binary);
  for (int i = 0; i < frames; ++i) {
    std::string line;
    if (!std::getline(in, line)) break;
    cv::Mat1w m(480, 640);
    in.read(reinterpret_cast<char*>(m.data), 640 * 480 * 2);
    got[static_cast<uint32_t>(std::stoul(line))] = m;
  }
  return got;
}

// One entry of a fakenect INDEX.txt: kind-wall_time-device_ts.extension.
struct FakenectEntry {
  std::string kind, extension;
  double time_s = 0;
  int64_t device_ts = 0;
  std::string Name() const {
    char t[32];
    std::snprintf(t, sizeof t, "%.6f", time_s);
    return kind + "-" + t + "-" + std::to_string(device_ts) + "." + extension;
  }
};

// Writes the fakenect folder `to` from `from`: each entry's file hard-linked
// under the name `rename` gives it (called once per pass for `passes`
// passes), the calibration and CSV files copied.
template <class Rename>
void RewriteFakenect(const std::filesystem::path& from, const std::filesystem::path& to, int passes,
                     Rename rename) {
  std::vector<FakenectEntry> entries;
  std::vector<std::string> names;
  {
    std::ifstream in(from / "INDEX.txt");
    const std::regex pattern(R"(([adr])-([0-9.]+)-([0-9]+)\.(\w+))");
    std::string line;
    std::smatch m;
    while (std::getline(in, line)) {
      ASSERT_TRUE(std::regex_match(line, m, pattern)) << line;
      entries.push_back({m[1], m[4], std::stod(m[2]), std::stoll(m[3])});
      names.push_back(line);
    }
  }
  ASSERT_FALSE(entries.empty()) << from;
  std::filesystem::create_directories(to);
  std::ofstream out(to / "INDEX.txt");
  for (int pass = 0; pass < passes; ++pass)
    for (size_t i = 0; i < entries.size(); ++i) {
      const std::string renamed = rename(entries[i], pass, entries).Name();
      std::filesystem::create_hard_link(from / names[i], to / renamed);
      out << renamed << "\n";
    }
  for (const auto& e : std::filesystem::directory_iterator(from))
    if (e.path().extension() == ".yaml" || e.path().extension() == ".csv")
      std::filesystem::copy_file(e.path(), to / e.path().filename());
}

// The recording `from` played `passes` times over, as one recording in `to`:
// each pass's wall time and device clock continue from the last one's end,
// one frame step later. A slow consumer that drops frames still receives as
// many as it asks for before the recording ends.
inline void LoopFakenect(const std::filesystem::path& from, const std::filesystem::path& to,
                         int passes) {
  RewriteFakenect(
      from, to, passes, [](FakenectEntry e, int pass, const std::vector<FakenectEntry>& all) {
        const double span_s = all.back().time_s - all.front().time_s;
        const int64_t span_ts = all.back().device_ts - all.front().device_ts;
        const double step_s = span_s / static_cast<double>(all.size());
        const int64_t step_ts = span_ts / static_cast<int64_t>(all.size());
        e.time_s += pass * (span_s + 2 * step_s);
        e.device_ts = (e.device_ts + pass * (span_ts + 2 * step_ts)) % (int64_t{1} << 32);
        return e;
      });
}

// A pseudo-terminal pair whose master side a thread reads into bytes(): the
// test's end of a serial link (the device side is name()).
class PtyReader {
 public:
  PtyReader() {
    int slave = -1;
    char name[256];
    if (openpty(&master_, &slave, name, nullptr, nullptr) != 0) return;
    ::close(slave);
    name_ = name;
    thread_ = std::thread([this] {
      uint8_t buf[256];
      while (reading_) {
        pollfd p{master_, POLLIN, 0};
        if (poll(&p, 1, 50) > 0) {
          const ssize_t n = ::read(master_, buf, sizeof buf);
          std::lock_guard<std::mutex> lock(mutex_);
          if (n > 0) bytes_.insert(bytes_.end(), buf, buf + n);
        }
      }
    });
  }
  ~PtyReader() { Stop(); }
  const std::string& name() const { return name_; }
  // Waits `settle_ms` for bytes in flight, stops reading and closes the master side.
  std::vector<uint8_t> Stop(int settle_ms = 200) {
    if (thread_.joinable()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(settle_ms));
      reading_ = false;
      thread_.join();
      ::close(master_);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    return bytes_;
  }

 private:
  int master_ = -1;
  std::string name_;
  std::atomic<bool> reading_{true};
  std::thread thread_;
  std::mutex mutex_;
  std::vector<uint8_t> bytes_;
};

// Runs a shell command; its exit code (-1 if it did not exit) and its stdout+stderr.
struct CommandResult {
  int code;
  std::string out;
};
inline CommandResult RunCommand(const std::string& command) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace depthgrasp::test
