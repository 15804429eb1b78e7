#include "io/open_recording.h"

#include "core/check.h"
#include "core/error.h"
#include "io/fakenect.h"
#include "io/pgm_source.h"
#include "io/png_source.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool RecordingOptions::Check(std::string* error) const {
  return OptionCheck("recording", error).Finite("fps", fps).Gt("fps", fps, 0.0).ok();
}

std::unique_ptr<FrameSource> OpenRecording(const fs::path& path, const RecordingOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw DataError({path.string()}, "no such file or folder");
  if (fs::is_directory(path, ec)) {
    if (fs::exists(path / "INDEX.txt")) {
      FakenectSource::Options o;
      o.byte_order = options.byte_order;
      o.load_rgb = options.load_rgb;
      o.load_accel = options.load_accel;
      return std::make_unique<FakenectSource>(path, o);
    }
    if (!ListFiles(path, ".pgm").empty())
      return std::make_unique<PgmSource>(path, PgmSource::Options{options.byte_order, options.fps});
    if (!ListFiles(path, ".png").empty())
      return std::make_unique<PngDepthSource>(path, PngDepthSource::Options{options.fps});
    throw DataError({path.string()},
                    "folder holds no recording (expected INDEX.txt, .pgm or .png depth files)");
  }
  const std::string ext = path.extension().string();
  if (ext == ".pgm")
    return std::make_unique<PgmSource>(path, PgmSource::Options{options.byte_order, options.fps});
  if (ext == ".png")
    return std::make_unique<PngDepthSource>(path, PngDepthSource::Options{options.fps});
  return std::make_unique<RawStreamSource>(
      path, RawStreamSource::Options{options.raw_layout, options.fps});
}

}  // namespace depthgrasp
