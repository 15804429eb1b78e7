#include "core/media.h"

#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <mutex>
#include <vector>

#include "core/error.h"
#include "core/files.h"

namespace depthgrasp::media {
namespace {

constexpr char kPlugin[] = "libdepthgrasp_media.so";

// Where the plugin may be: $DEPTHGRASP_MEDIA_LIBRARY, beside the running
// program, the build tree it was built in, ../lib of the program, then the
// loader's own search path (an installed copy).
std::vector<std::string> Candidates() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("DEPTHGRASP_MEDIA_LIBRARY")) out.emplace_back(env);
  if (const std::filesystem::path dir = ProgramDir(); !dir.empty()) {
    out.push_back((dir / kPlugin).string());
    out.push_back((dir.parent_path() / "lib" / kPlugin).string());
  }
#ifdef DEPTHGRASP_MEDIA_BUILD_PATH
  out.emplace_back(DEPTHGRASP_MEDIA_BUILD_PATH);
#endif
  out.emplace_back(kPlugin);
  return out;
}

const Api& Plugin() {
  static std::once_flag once;
  static const Api* api = nullptr;
  static std::string failure;
  std::call_once(once, [] {
    std::string tried;
    for (const std::string& path : Candidates()) {
      if (path.find('/') != std::string::npos && !std::filesystem::exists(path)) continue;
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        tried += (tried.empty() ? "" : "; ") + std::string(dlerror());
        continue;
      }
      auto* entry = reinterpret_cast<const Api* (*)()>(dlsym(handle, "depthgrasp_media_api"));
      const Api* a = entry ? entry() : nullptr;
      if (a && a->version == kApiVersion) {
        api = a;
        return;
      }
      tried +=
          (tried.empty() ? "" : "; ") + path + ": not a depthgrasp media plugin of this version";
    }
    failure = std::string(kPlugin) + " (images, video, windows) could not be loaded: " +
              (tried.empty() ? "not found beside the program or in the build tree" : tried);
  });
  if (!api) throw IoError(failure);
  return *api;
}

}  // namespace

cv::Mat ReadImage(const std::filesystem::path& path, ImageMode mode) {
  cv::Mat out;
  if (!Plugin().read_image(path.c_str(), static_cast<int>(mode), &out)) return {};
  return out;
}

bool WriteImage(const std::filesystem::path& path, const cv::Mat& image) {
  return Plugin().write_image(path.c_str(), image);
}

VideoFile::~VideoFile() { Close(); }

bool VideoFile::Open(const std::filesystem::path& path, const char fourcc[4], double fps,
                     cv::Size size) {
  Close();
  const int code = (fourcc[0] & 255) | ((fourcc[1] & 255) << 8) | ((fourcc[2] & 255) << 16) |
                   ((fourcc[3] & 255) << 24);
  handle_ = Plugin().video_open(path.c_str(), code, fps, size.width, size.height);
  return handle_ != nullptr;
}

void VideoFile::Write(const cv::Mat& bgr) {
  if (handle_) Plugin().video_write(handle_, bgr);
}

void VideoFile::Close() {
  if (handle_) Plugin().video_close(handle_);
  handle_ = nullptr;
}

void OpenWindow(const std::string& name) { Plugin().window_open(name.c_str()); }
void ShowInWindow(const std::string& name, const cv::Mat& image) {
  Plugin().window_show(name.c_str(), image);
}
int WaitKey(int ms) { return Plugin().window_wait_key(ms); }
void CloseWindows() { Plugin().windows_close(); }

}  // namespace depthgrasp::media
