// Shared by the libFuzzer targets: bad input may only end in the project's
// located errors (DataError, UsageError, IoError); any other exception, a
// crash, a sanitizer report or a hang is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "io/fakenect.h"

namespace depthgrasp::fuzz {

// A scratch folder for this process under /dev/shm (or the temporary folder),
// removed at exit. The path lives on the heap: a function registered with
// atexit while a static is being initialised runs after that static's
// destructor, so it must not read a static.
inline const std::filesystem::path& Scratch() {
  static const std::filesystem::path* dir = [] {
    std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                     ? std::filesystem::path("/dev/shm")
                                     : std::filesystem::temp_directory_path();
    auto* d = new std::filesystem::path(base / ("depthgrasp-fuzz-" + std::to_string(getpid())));
    std::filesystem::create_directories(*d);
    return d;
  }();
  static const bool cleanup_registered = [] {
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(*dir, ec);
    });
    return true;
  }();
  (void)cleanup_registered;
  return *dir;
}

inline void WriteFile(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}
inline void WriteFile(const std::filesystem::path& path, const std::string& text) {
  WriteFile(path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

// Runs `body`; the located errors are the expected outcome of bad input.
template <class F>
int Guard(F&& body) {
  try {
    body();
  } catch (const DataError&) {
  } catch (const UsageError&) {
  } catch (const IoError&) {
  }
  return 0;
}

// A fakenect folder with one valid frame (depth, RGB, accelerometer) whose
// INDEX.txt and device.json the targets replace; returns its folder.
inline const std::filesystem::path& FakenectFixture() {
  static const std::filesystem::path dir = [] {
    auto d = Scratch() / "fakenect";
    std::filesystem::remove_all(d);
    FakenectWriter w(d);
    RawFrame f;
    f.depth = cv::Mat1w(480, 640, static_cast<uint16_t>(800));
    f.rgb = cv::Mat3b(480, 640, cv::Vec3b(10, 20, 30));
    f.accel = AccelSample{};
    f.accel->y = 819;
    f.device_ts = 2002155;
    f.host_s = 1.5;
    w.AddFrame(f);
    w.Close();
    return d;
  }();
  return dir;
}

}  // namespace depthgrasp::fuzz
