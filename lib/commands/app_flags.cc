#include "commands/app_flags.h"

#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace depthgrasp::commands {
namespace {

cv::Rect ParseRegion(const std::string& text) {
  int x = 0, y = 0, w = 0, h = 0;
  char end = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d,%d%c", &x, &y, &w, &h, &end) != 4 || x < 0 || y < 0 ||
      w <= 0 || h <= 0)
    throw UsageError("--region '" + text +
                     "': expected x,y,width,height in depth pixels (positive width and height)");
  return {x, y, w, h};
}

cv::Vec3d ParseVec3(const std::string& flag, const std::string& text) {
  double a = 0, b = 0, c = 0;
  char end = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &a, &b, &c, &end) != 3 ||
      !std::isfinite(a + b + c))
    throw UsageError(flag + " '" + text + "': expected x,y,z in metres");
  return {a, b, c};
}

}  // namespace

void AddPenFlags(CLI::App* app, PenOptions* p, std::filesystem::path* truth, PenFlags* f) {
  app->add_option("--near-m", p->near_m, "the pen is down from this depth ...")
      ->capture_default_str();
  app->add_option("--far-m", p->far_m, "... to this depth")->capture_default_str();
  app->add_option("--region", f->region,
                  "and only inside this depth-image region: x,y,width,height");
  app->add_option("--gap-ms", p->gap_ms,
                  "a stroke breaks when the pen is lost for longer than this")
      ->capture_default_str();
  app->add_option("--max-jump-m", p->max_jump_m, "... or jumps further than this between frames")
      ->capture_default_str();
  app->add_option("--step-mm", p->step_m, "arc-length spacing of the drawn strokes")
      ->transform([](std::string s) { return std::to_string(std::stod(s) * 1e-3); });
  app->add_option("--zone", f->zones,
                  "a box x0,y0,z0,x1,y1,z1 (metres, depth camera frame) whose foreground points "
                  "are counted per frame; repeatable");
  app->add_option("--zone-min-points", p->zone_min_points,
                  "a zone is entered when it holds this many points")
      ->capture_default_str();
  app->add_option("--truth", *truth,
                  "pen-truth.csv (synth --scene pen) to score the drawing against");
}

void ApplyPenFlags(const PenFlags& f, PenOptions* pen) {
  if (!f.region.empty()) pen->region = ParseRegion(f.region);
  for (size_t k = 0; k < f.zones.size(); ++k)
    pen->zones.push_back(ParseZone(f.zones[k], static_cast<int>(k)));
}

void AddGestureFlags(CLI::App* app, GestureOptions* g, NxtOptions* motors, std::string* nxt,
                     std::filesystem::path* labels) {
  app->add_option("--labels", *labels,
                  "gestures.csv (start_frame,end_frame,command) to score against");
  app->add_option("--nxt", *nxt, "serial device of a LEGO NXT (Bluetooth: /dev/rfcomm0)");
  app->add_option("--left-port", motors->left_port, "left drive motor, 0-2 = A-C")
      ->capture_default_str();
  app->add_option("--right-port", motors->right_port, "right drive motor")->capture_default_str();
  app->add_option("--power", motors->power, "motor power, 1-100")->capture_default_str();
  app->add_option("--accept", g->accept, "largest accepted DTW distance")->capture_default_str();
  app->add_option("--speed-window-s", g->speed_window_s, "palm speed from positions this far apart")
      ->capture_default_str();
  app->add_option("--rest-speed", g->rest_speed_m_s,
                  "a motion ends when the palm stays slower than this (m/s)")
      ->capture_default_str();
  app->add_option("--samples", g->samples, "points each motion is resampled to for DTW")
      ->capture_default_str();
  app->add_option("--band", g->band, "DTW band, share of the samples (0 = no warping)")
      ->capture_default_str();
  app->add_option("--margin", g->margin,
                  "the best command's distance times this must beat the others'")
      ->capture_default_str();
  app->add_option("--stop-hold-s", g->stop_hold_s,
                  "stop: open hand still this long (longer than the rests around gestures)")
      ->capture_default_str();
  app->add_option("--stop-still-speed", g->stop_still_speed_m_s,
                  "stop: the palm slower than this (m/s) when it fires")
      ->capture_default_str();
}

void AddArmFlags(CLI::App* app, ArmOptions* a, std::string* point,
                 std::filesystem::path* servo_calibration, std::string* serial, ArmFlags* f) {
  app->add_option("--point", *point,
                  "tracked point to follow: palm_center, index_tip, ... or closest")
      ->capture_default_str();
  app->add_option("--upper-m", a->upper_m, "shoulder to elbow")->capture_default_str();
  app->add_option("--lower-m", a->lower_m, "elbow to hand")->capture_default_str();
  app->add_flag("--elbow-down", f->elbow_down, "bend the elbow the other way");
  app->add_option("--workspace-min", f->ws_min,
                  "workspace box corner x,y,z (m, depth camera frame)");
  app->add_option("--workspace-max", f->ws_max, "the opposite corner");
  app->add_option("--max-deg-per-s", a->max_deg_per_s, "servo command rate limit (0 = none)")
      ->capture_default_str();
  app->add_option("--servo-calibration", *servo_calibration,
                  "YAML with each servo's pulse widths at 0, 90 and 180 degrees");
  app->add_option("--serial", *serial,
                  "serial device of the Arduino (e.g. /dev/ttyACM0): 2-byte packets");
}

void ApplyArmFlags(const ArmFlags& f, ArmOptions* arm) {
  arm->elbow_up = !f.elbow_down;
  if (!f.ws_min.empty()) arm->workspace_min_m = ParseVec3("--workspace-min", f.ws_min);
  if (!f.ws_max.empty()) arm->workspace_max_m = ParseVec3("--workspace-max", f.ws_max);
}

}  // namespace depthgrasp::commands
