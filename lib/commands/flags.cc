#include "commands/flags.h"

#include <cstdio>
#include <vector>

#include "core/error.h"

namespace depthgrasp::commands {

void AddRecordingFlags(CLI::App* app, RecordingFlags* f) {
  app->add_option("--byte-order", f->byte_order,
                  "PGM sample byte order: auto (detected), big or little")
      ->check(CLI::IsMember({"auto", "big", "little"}))
      ->capture_default_str();
  app->add_option("--raw-layout", f->raw_layout,
                  "raw stream layout: auto (from extension/size), unpacked11, packed11, packed10")
      ->check(CLI::IsMember({"auto", "unpacked11", "packed11", "packed10"}))
      ->capture_default_str();
  app->add_option("--fps", f->fps, "frame rate for formats without timestamps")
      ->capture_default_str()
      ->each([f](const std::string&) { f->fps_given = true; });
  app->add_option("--depth-unit-mm", f->depth_unit_mm,
                  "PNG folders: millimetres per PNG unit (default: the folder's dataset.yaml, "
                  "else 1; 0.2 is TUM's 5000 per metre, 0.125 the RealSense SR305's)");
  app->add_option("--topic", f->topic,
                  "ROS bags: the depth image topic (default: the first depth image topic)");
}

void AddRecordingRunFlags(CLI::App* app, bool* overwrite, bool* skip_bad_frames,
                          RecordingFlags* flags) {
  app->add_flag(flag::kOverwrite.Long(), *overwrite, "replace an existing output folder");
  app->add_flag("--skip-bad-frames", *skip_bad_frames,
                "record bad frames in the summary and go on");
  AddRecordingFlags(app, flags);
}

std::string FlagForKey(const std::string& key) {
  // Matched on the key's end: the scope before it depends on the command
  // ("background.frames", "tracking.background.frames").
  static const std::pair<const char*, const char*> kFlags[] = {
      {"background.frames", "--background"},
      {"background.min_margin_m", "--background-margin-m"},
      {"background.sigmas", "--background-sigmas"},
      {"background.uncover_frames", "--background-uncover"},
      {"kalman.accel_noise", "--kalman-q"},
      {"kalman.manoeuvre_jerk_noise", "--kalman-manoeuvre-q"},
      {"kalman.gentle_jerk_noise", "--kalman-gentle-q"},
      {"kalman.measurement_sigma_m", "--kalman-r-m"},
      {"recording.depth_unit_mm", "--depth-unit-mm"},
  };
  for (const auto& [k, flag] : kFlags) {
    const std::string tail = k;
    if (key == tail || (key.size() > tail.size() &&
                        key.compare(key.size() - tail.size(), tail.size(), tail) == 0 &&
                        key[key.size() - tail.size() - 1] == '.'))
      return flag;
  }
  return "";
}

void AddBackgroundFlags(CLI::App* app, BackgroundOptions* o) {
  app->add_option("--background", o->frames,
                  "learn the static scene from the first N frames; then only nearer, moving or "
                  "new surfaces are tracked (0 = off)")
      ->capture_default_str();
  app->add_option("--background-margin-m", o->min_margin_m,
                  "foreground is at least this much nearer than the background")
      ->capture_default_str();
  app->add_option("--background-sigmas", o->sigmas,
                  "... and this many of the pixel's spread and the sensor's noise")
      ->capture_default_str();
  app->add_option("--background-uncover", o->uncover_frames,
                  "a pixel read farther than its background for N frames in a row takes the new "
                  "depth (what was learned there has left; 0 = never)")
      ->capture_default_str();
}

namespace {

// The filter's flags and the fields they set: one table for adding them and
// for an application's tracker defaults where they are not given.
struct FilterFlag {
  const char* name;
  const char* help;
  double& (*number)(TrackerOptions&);  // a numeric flag's field, or
  int& (*count)(TrackerOptions&);      // a whole number's, or
  bool& (*off)(TrackerOptions&);       // the field a switch sets to false
};

const std::vector<FilterFlag>& FilterFlags() {
  static const std::vector<FilterFlag> flags = {
      {"--closest-pixels", "closest tracker: nearest pixels averaged", nullptr,
       [](TrackerOptions& t) -> int& { return t.closest_pixels; }, nullptr},
      {"--kalman-q", "filter: process noise of the steady model (m^2/s^3)",
       [](TrackerOptions& t) -> double& { return t.kalman.accel_noise; }, nullptr, nullptr},
      {"--kalman-manoeuvre-q",
       "filter: white-jerk noise of the constant-acceleration manoeuvre model (m^2/s^5); 0 = none",
       [](TrackerOptions& t) -> double& { return t.kalman.manoeuvre_jerk_noise; }, nullptr,
       nullptr},
      {"--kalman-gentle-q",
       "filter: white-jerk noise of the gentle constant-acceleration model (m^2/s^5); 0 = none",
       [](TrackerOptions& t) -> double& { return t.kalman.gentle_jerk_noise; }, nullptr, nullptr},
      {"--kalman-r-m", "filter: measurement noise sigma (m), the start of its estimate",
       [](TrackerOptions& t) -> double& { return t.kalman.measurement_sigma_m; }, nullptr, nullptr},
      {"--kalman-fixed-r",
       "filter: keep the measurement noise at --kalman-r-m instead of estimating it", nullptr,
       nullptr, [](TrackerOptions& t) -> bool& { return t.kalman.adaptive_noise; }},
  };
  return flags;
}

}  // namespace

void AddFilterFlags(CLI::App* app, TrackerOptions* t) {
  for (const FilterFlag& f : FilterFlags()) {
    if (f.number)
      app->add_option(f.name, f.number(*t), f.help)->capture_default_str();
    else if (f.count)
      app->add_option(f.name, f.count(*t), f.help)->capture_default_str();
    else
      app->add_flag_callback(
          f.name, [t, off = f.off] { off(*t) = false; }, f.help);
  }
}

TrackerOptions WithDefaultsNotGiven(const CLI::App& app, const TrackerOptions& defaults,
                                    TrackerOptions given) {
  TrackerOptions t = defaults;
  t.kind = given.kind;
  t.background = given.background;
  t.mirrored = given.mirrored;
  for (const FilterFlag& f : FilterFlags()) {
    if (app.count(f.name) == 0) continue;
    if (f.number) f.number(t) = f.number(given);
    if (f.count) f.count(t) = f.count(given);
    if (f.off) f.off(t) = f.off(given);
  }
  return t;
}

void AddTrackerFlags(CLI::App* app, TrackerOptions* t) {
  auto& d = t->detector.segment;
  app->add_option("--tracker", t->kind, "hand or closest")
      ->check(CLI::IsMember({"hand", "closest"}))
      ->capture_default_str();
  app->add_option("--near-m", d.near_m, "nearest depth considered")->capture_default_str();
  app->add_option("--far-m", d.far_m, "farthest depth considered")->capture_default_str();
  app->add_option("--band-m", d.band_m, "depth band kept behind the nearest blob")
      ->capture_default_str();
  app->add_option("--min-blob-px", d.min_blob_px, "smallest blob taken for a hand")
      ->capture_default_str();
  AddFilterFlags(app, t);
  app->add_option("--max-coast-s", t->kalman.max_coast_s, "longest gap bridged by prediction")
      ->capture_default_str();
  app->add_flag("--mirrored", t->mirrored,
                "the images are mirrored left to right (OpenNI's default): report the other hand");
  AddBackgroundFlags(app, &t->background);
}

void ParseBoardSize(const std::string& text, int* cols, int* rows) {
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d", cols, &x, rows) != 3 || (x != 'x' && x != 'X'))
    throw UsageError("board = '" + text + "': expected COLSxROWS inner corners, e.g. 8x6");
}

}  // namespace depthgrasp::commands
