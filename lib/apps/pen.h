// The second source paper's "invisible pen": the tracked closest point draws
// while it is inside a depth band (and an optional image region). The points
// are the closest-point tracker's filtered state; strokes break where the pen
// leaves the band or is lost for longer than a gap, and each stroke is
// resampled to even arc length for drawing. Zones are boxes in the depth
// camera's frame that report how many foreground points they hold.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "camera/pinhole.h"
#include "core/csv.h"
#include "tracking/observation.h"

namespace depthgrasp {

// A box in the depth camera's frame (metres), with a name for zones.csv.
struct Zone {
  std::string name;
  cv::Vec3d min_m, max_m;
};

// "x0,y0,z0,x1,y1,z1" (metres, either corner order) -> a zone named zone<index>.
// Throws UsageError naming the text otherwise.
Zone ParseZone(const std::string& text, int index);

struct PenOptions {
  double near_m = 0.5;       // the pen is down only at depths from near_m ...
  double far_m = 1.0;        // ... to far_m
  cv::Rect region;           // and only inside this depth-image region (empty = everywhere)
  double gap_ms = 150;       // a stroke breaks when the pen is lost for longer than this
  double max_jump_m = 0.06;  // ... or jumps further than this from one frame to the next
  double step_m = 0.002;     // arc-length spacing of the resampled strokes
  int min_points = 3;        // strokes of fewer measured points are dropped as noise
  std::vector<Zone> zones;
  int zone_min_points = 50;  // a zone is entered when it holds at least this many points
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// One smoothed pen point (a frame of a stroke).
struct PenPoint {
  int64_t frame = 0;
  uint32_t device_ts = 0;
  double t_s = 0;
  cv::Vec3d position_m;
  cv::Point2d pixel;
};

struct Stroke {
  std::vector<PenPoint> points;        // as the frames gave them
  std::vector<cv::Vec3d> resampled_m;  // even arc length, step_m apart (ends kept)
  double length_m = 0;
};

// One frame's count of points in one zone.
struct ZoneSample {
  int64_t frame = 0;
  uint32_t device_ts = 0;
  std::string zone;
  int points = 0;
  bool inside = false;
  std::string event;  // "entered", "left" or empty
};

// The pen's accuracy against a truth trajectory (pen-truth.csv of `synth --scene pen`).
struct PenScore {
  int truth_strokes = 0, strokes = 0;
  int spurious_strokes = 0;                  // strokes beyond the truth's
  double path_mean_mm = 0, path_p95_mm = 0;  // drawn path to the truth path
  int latency_frames = 0;  // the lag that best aligns the smoothed points with the truth
  int64_t truth_points = 0, drawn_points = 0;
  nlohmann::json ToJson() const;
};

class PenSession {
 public:
  PenSession(const PenOptions& options, const PinholeCamera& camera);
  // One tracked frame of the closest-point tracker; `depth_m` is the depth it
  // searched (foreground only with a background model; may be empty).
  void Add(const TrackFrame& frame, const cv::Mat1f& depth_m);
  // Closes the last stroke; the strokes with at least min_points points.
  const std::vector<Stroke>& Finish();
  const std::vector<Stroke>& strokes() const { return strokes_; }
  // The stroke being drawn (its measured points only), if the pen is down.
  const std::optional<Stroke>& open_stroke() const { return open_; }
  const std::vector<ZoneSample>& zone_samples() const { return zones_; }
  // Per zone: frames inside and times entered.
  nlohmann::json ZoneSummary() const;

 private:
  void CloseStroke();
  void CountZones(const TrackFrame& frame, const cv::Mat1f& depth_m);

  PenOptions options_;
  PinholeCamera camera_;
  std::vector<Stroke> strokes_;
  std::optional<Stroke> open_;
  double last_down_s_ = 0;
  std::vector<ZoneSample> zones_;
  std::vector<bool> inside_;
  cv::Mat2f rays_;  // the depth camera's normalised rays, for zones
};

// Points of `points` resampled at even arc length `step` (first and last kept).
std::vector<cv::Vec3d> ResampleByArcLength(const std::vector<cv::Vec3d>& points, double step);

// Scores strokes against a truth table with columns frame, x_m, y_m, z_m: the
// truth's pen is down where its point lies in the options' band and region.
PenScore ScorePen(const std::vector<Stroke>& strokes, const CsvTable& truth,
                  const PenOptions& options, const PinholeCamera& camera);

// strokes.csv: stroke,frame,device_ts,x_m,y_m,z_m,u,v.
std::string StrokesCsv(const std::vector<Stroke>& strokes);
// zones.csv: frame,device_ts,zone,points,inside,event.
std::string ZonesCsv(const std::vector<ZoneSample>& samples);
// The strokes (resampled, in image coordinates) over a faint depth image.
cv::Mat3b DrawStrokes(const std::vector<Stroke>& strokes, const cv::Mat1f& depth_m,
                      const PinholeCamera& camera, const PenOptions& options);
// The same as SVG, with the depth image linked as `background_png` beside it.
std::string StrokesSvg(const std::vector<Stroke>& strokes, const PinholeCamera& camera,
                       const std::string& background_png);

}  // namespace depthgrasp
