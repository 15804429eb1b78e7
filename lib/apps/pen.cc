#include "apps/pen.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "camera/back_projector.h"
#include "core/check.h"
#include "core/error.h"
#include "core/stats.h"

namespace depthgrasp {
namespace {

std::string Num(double v, const char* format = "%.6f") {
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

bool InRegion(const cv::Rect& region, const cv::Point2d& px) {
  return region.empty() || region.contains(cv::Point(static_cast<int>(std::floor(px.x)),
                                                     static_cast<int>(std::floor(px.y))));
}

// Distance from p to segment ab.
double SegmentDistance(const cv::Vec3d& p, const cv::Vec3d& a, const cv::Vec3d& b) {
  const cv::Vec3d ab = b - a;
  const double len2 = ab.dot(ab);
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return cv::norm(p - (a + s * ab));
}

const cv::Scalar kStrokeColours[] = {{200, 60, 20},  {30, 120, 230}, {40, 160, 40},
                                     {160, 40, 160}, {20, 160, 200}, {90, 90, 200}};

}  // namespace

Zone ParseZone(const std::string& text, int index) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(x))
      throw UsageError("--zone '" + text + "': '" + item + "' is not a number");
    v.push_back(x);
  }
  if (v.size() != 6)
    throw UsageError("--zone '" + text + "': expected six numbers x0,y0,z0,x1,y1,z1 in metres");
  Zone z;
  z.name = "zone" + std::to_string(index);
  for (int k = 0; k < 3; ++k) {
    z.min_m[k] = std::min(v[k], v[k + 3]);
    z.max_m[k] = std::max(v[k], v[k + 3]);
  }
  if (z.max_m[2] <= 0) throw UsageError("--zone '" + text + "': the box lies behind the sensor");
  return z;
}

bool PenOptions::Check(std::string* error) const {
  OptionCheck c("pen", error);
  c.Gt("near_m", near_m, 0.0)
      .Finite("far_m", far_m)
      .That(far_m > near_m, "far_m", far_m, "must be > near_m")
      .Ge("gap_ms", gap_ms, 0.0)
      .Gt("max_jump_m", max_jump_m, 0.0)
      .Gt("step_m", step_m, 0.0)
      .Ge("min_points", min_points, 1)
      .Ge("zone_min_points", zone_min_points, 1)
      .That(region.empty() || (region.x >= 0 && region.y >= 0), "region", region.x,
            "must lie in the image");
  return c.ok();
}

nlohmann::json PenOptions::ToJson() const {
  nlohmann::json zs = nlohmann::json::array();
  for (const Zone& z : zones)
    zs.push_back({{"name", z.name},
                  {"min_m", {z.min_m[0], z.min_m[1], z.min_m[2]}},
                  {"max_m", {z.max_m[0], z.max_m[1], z.max_m[2]}}});
  nlohmann::json j = {{"near_m", near_m}, {"far_m", far_m},
                      {"gap_ms", gap_ms}, {"max_jump_m", max_jump_m},
                      {"step_m", step_m}, {"min_points", min_points},
                      {"zones", zs},      {"zone_min_points", zone_min_points}};
  if (!region.empty())
    j["region"] = {region.x, region.y, region.width, region.height};
  else
    j["region"] = nullptr;
  return j;
}

nlohmann::json PenScore::ToJson() const {
  return {{"truth_strokes", truth_strokes},       {"strokes", strokes},
          {"spurious_strokes", spurious_strokes}, {"path_mean_mm", path_mean_mm},
          {"path_p95_mm", path_p95_mm},           {"latency_frames", latency_frames},
          {"truth_points", truth_points},         {"drawn_points", drawn_points}};
}

PenSession::PenSession(const PenOptions& options, const PinholeCamera& camera)
    : options_(options), camera_(camera), inside_(options.zones.size(), false) {
  std::string why;
  if (!options_.Check(&why)) throw UsageError(why);
}

void PenSession::Add(const TrackFrame& frame, const cv::Mat1f& depth_m) {
  const auto it = frame.points.find("closest");
  const bool measured =
      frame.status == TrackStatus::kTracked && it != frame.points.end() && it->second.filtered;
  const double gap_s = options_.gap_ms * 1e-3;
  if (measured) {
    const cv::Vec3d p = it->second.filtered->position_m;
    const cv::Point2d px = camera_.Project({p[0], p[1], p[2]});
    const bool down =
        p[2] >= options_.near_m && p[2] <= options_.far_m && InRegion(options_.region, px);
    if (down) {
      if (open_ && (frame.t_s - last_down_s_ > gap_s ||
                    cv::norm(p - open_->points.back().position_m) > options_.max_jump_m))
        CloseStroke();
      if (!open_) open_.emplace();
      open_->points.push_back({frame.frame, frame.device_ts, frame.t_s, p, px});
      last_down_s_ = frame.t_s;
    } else {
      CloseStroke();
    }
  } else if (open_ && frame.t_s - last_down_s_ > gap_s) {
    CloseStroke();
  }
  CountZones(frame, depth_m);
}

void PenSession::CloseStroke() {
  if (!open_) return;
  Stroke s = std::move(*open_);
  open_.reset();
  if (static_cast<int>(s.points.size()) < options_.min_points) return;
  std::vector<cv::Vec3d> pts;
  for (const PenPoint& p : s.points) pts.push_back(p.position_m);
  for (size_t k = 1; k < pts.size(); ++k) s.length_m += cv::norm(pts[k] - pts[k - 1]);
  s.resampled_m = ResampleByArcLength(pts, options_.step_m);
  strokes_.push_back(std::move(s));
}

const std::vector<Stroke>& PenSession::Finish() {
  CloseStroke();
  return strokes_;
}

void PenSession::CountZones(const TrackFrame& frame, const cv::Mat1f& depth_m) {
  if (options_.zones.empty()) return;
  if (!depth_m.empty() && rays_.empty()) rays_ = BackProjector(camera_).rays();
  for (size_t k = 0; k < options_.zones.size(); ++k) {
    const Zone& zone = options_.zones[k];
    int count = 0;
    if (!depth_m.empty()) {
      // Only pixels whose ray can meet the box: its corners' image, widened a little.
      double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
      bool behind = false;
      for (int c = 0; c < 8 && !behind; ++c) {
        const cv::Point3d q((c & 1) ? zone.max_m[0] : zone.min_m[0],
                            (c & 2) ? zone.max_m[1] : zone.min_m[1],
                            (c & 4) ? zone.max_m[2] : zone.min_m[2]);
        behind = q.z <= 0.05;
        const cv::Point2d px = camera_.Project(q);
        u0 = std::min(u0, px.x), v0 = std::min(v0, px.y);
        u1 = std::max(u1, px.x), v1 = std::max(v1, px.y);
      }
      cv::Rect r(0, 0, depth_m.cols, depth_m.rows);
      if (!behind) {
        const double lo = -1e5, hi = 1e5;  // keeps far-off corners in int range
        const int a = static_cast<int>(std::clamp(std::floor(u0) - 3, lo, hi));
        const int b = static_cast<int>(std::clamp(std::floor(v0) - 3, lo, hi));
        r &= cv::Rect(cv::Point(a, b),
                      cv::Point(static_cast<int>(std::clamp(std::ceil(u1) + 4, lo, hi)),
                                static_cast<int>(std::clamp(std::ceil(v1) + 4, lo, hi))));
      }
      for (int v = r.y; v < r.y + r.height; ++v)
        for (int u = r.x; u < r.x + r.width; ++u) {
          const float z = depth_m(v, u);
          if (!(z >= zone.min_m[2] && z <= zone.max_m[2])) continue;
          const cv::Vec2f n = rays_(v, u);
          const double x = n[0] * z, y = n[1] * z;
          count +=
              x >= zone.min_m[0] && x <= zone.max_m[0] && y >= zone.min_m[1] && y <= zone.max_m[1];
        }
    }
    ZoneSample s{frame.frame, frame.device_ts, zone.name, count, count >= options_.zone_min_points,
                 ""};
    if (s.inside != inside_[k]) s.event = s.inside ? "entered" : "left";
    inside_[k] = s.inside;
    zones_.push_back(std::move(s));
  }
}

nlohmann::json PenSession::ZoneSummary() const {
  std::map<std::string, std::pair<int64_t, int64_t>> per;  // frames inside, entries
  for (const Zone& z : options_.zones) per[z.name] = {0, 0};
  for (const ZoneSample& s : zones_) {
    per[s.zone].first += s.inside;
    per[s.zone].second += s.event == "entered";
  }
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, v] : per) j[name] = {{"frames_inside", v.first}, {"entered", v.second}};
  return j;
}

std::vector<cv::Vec3d> ResampleByArcLength(const std::vector<cv::Vec3d>& points, double step) {
  if (points.size() < 2) return points;
  std::vector<cv::Vec3d> out{points.front()};
  double carried = 0;  // arc length since the last output point
  for (size_t k = 1; k < points.size(); ++k) {
    const cv::Vec3d a = points[k - 1], b = points[k];
    const double len = cv::norm(b - a);
    double s = step - carried;  // distance along ab to the next output point
    while (s <= len) {
      out.push_back(a + (b - a) * (s / len));
      s += step;
    }
    carried = len - (s - step);
  }
  if (cv::norm(out.back() - points.back()) > 1e-9) out.push_back(points.back());
  return out;
}

PenScore ScorePen(const std::vector<Stroke>& strokes, const CsvTable& truth,
                  const PenOptions& options, const PinholeCamera& camera) {
  const int frame_col = truth.Column("frame"), x_col = truth.Column("x_m"),
            y_col = truth.Column("y_m"), z_col = truth.Column("z_m");
  std::map<int64_t, cv::Vec3d> truth_at;
  std::vector<std::vector<cv::Vec3d>> paths;
  int64_t last_down = std::numeric_limits<int64_t>::min();
  PenScore score;
  for (size_t r = 0; r < truth.rows(); ++r) {
    const int64_t frame = truth.Integer(r, frame_col, 0, kMaxFrame);
    const cv::Vec3d q(truth.Number(r, x_col), truth.Number(r, y_col), truth.Number(r, z_col));
    if (!std::isfinite(q[0] + q[1] + q[2])) continue;
    const std::optional<cv::Vec3d> p = q;
    truth_at[frame] = *p;
    const bool down = (*p)[2] >= options.near_m && (*p)[2] <= options.far_m &&
                      InRegion(options.region, camera.Project({(*p)[0], (*p)[1], (*p)[2]}));
    if (!down) continue;
    if (frame != last_down + 1) paths.emplace_back();
    paths.back().push_back(*p);
    last_down = frame;
    ++score.truth_points;
  }
  score.truth_strokes = static_cast<int>(paths.size());
  score.strokes = static_cast<int>(strokes.size());
  score.spurious_strokes = std::max(0, score.strokes - score.truth_strokes);
  std::vector<double> d;
  for (const Stroke& s : strokes)
    for (const cv::Vec3d& q : s.resampled_m) {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& path : paths) {
        if (path.size() == 1) best = std::min(best, cv::norm(q - path[0]));
        for (size_t k = 1; k < path.size(); ++k)
          best = std::min(best, SegmentDistance(q, path[k - 1], path[k]));
      }
      d.push_back(best * 1e3);
    }
  score.drawn_points = static_cast<int64_t>(d.size());
  if (!d.empty() && !paths.empty()) {
    double sum = 0;
    for (double x : d) sum += x;
    score.path_mean_mm = sum / d.size();
    score.path_p95_mm = Percentile(d, 0.95);
  } else {
    score.path_mean_mm = score.path_p95_mm = std::numeric_limits<double>::quiet_NaN();
  }
  // Latency: the shift of the truth in frames that brings it nearest the smoothed points.
  double best = std::numeric_limits<double>::infinity();
  for (int lag = 0; lag <= 10; ++lag) {
    double sum = 0;
    int n = 0;
    for (const Stroke& s : strokes)
      for (const PenPoint& p : s.points)
        if (const auto it = truth_at.find(p.frame - lag); it != truth_at.end()) {
          sum += cv::norm(p.position_m - it->second);
          ++n;
        }
    if (n > 0 && sum / n < best) best = sum / n, score.latency_frames = lag;
  }
  return score;
}

std::string StrokesCsv(const std::vector<Stroke>& strokes) {
  std::string out = "stroke,frame,device_ts,x_m,y_m,z_m,u,v\n";
  for (size_t k = 0; k < strokes.size(); ++k)
    for (const PenPoint& p : strokes[k].points)
      out += std::to_string(k) + "," + std::to_string(p.frame) + "," + std::to_string(p.device_ts) +
             "," + Num(p.position_m[0]) + "," + Num(p.position_m[1]) + "," + Num(p.position_m[2]) +
             "," + Num(p.pixel.x, "%.3f") + "," + Num(p.pixel.y, "%.3f") + "\n";
  return out;
}

std::string ZonesCsv(const std::vector<ZoneSample>& samples) {
  std::string out = "frame,device_ts,zone,points,inside,event\n";
  for (const ZoneSample& s : samples)
    out += std::to_string(s.frame) + "," + std::to_string(s.device_ts) + "," + s.zone + "," +
           std::to_string(s.points) + "," + (s.inside ? "1" : "0") + "," + s.event + "\n";
  return out;
}

cv::Mat3b DrawStrokes(const std::vector<Stroke>& strokes, const cv::Mat1f& depth_m,
                      const PinholeCamera& camera, const PenOptions& options) {
  cv::Mat3b img(camera.height, camera.width, cv::Vec3b(255, 255, 255));
  if (!depth_m.empty()) {
    // Faint: near surfaces light grey, far ones lighter, no depth white.
    for (int v = 0; v < std::min(img.rows, depth_m.rows); ++v)
      for (int u = 0; u < std::min(img.cols, depth_m.cols); ++u)
        if (const float z = depth_m(v, u); z > 0) {
          const double g = 150 + 90 * std::clamp((z - options.near_m) / 3.0, 0.0, 1.0);
          img(v, u) = cv::Vec3b::all(static_cast<uint8_t>(g));
        }
  }
  if (!options.region.empty())
    cv::rectangle(img, options.region, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  for (size_t k = 0; k < strokes.size(); ++k) {
    std::vector<cv::Point> line;
    for (const cv::Vec3d& p : strokes[k].resampled_m) {
      const cv::Point2d px = camera.Project({p[0], p[1], p[2]});
      line.emplace_back(cvRound(px.x * 4), cvRound(px.y * 4));  // 2 fractional bits
    }
    const cv::Scalar colour = kStrokeColours[k % std::size(kStrokeColours)];
    cv::polylines(img, line, false, colour, 2, cv::LINE_AA, 2);
    if (!line.empty())
      cv::putText(img, std::to_string(k), line.front() / 4 + cv::Point(4, -4),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv::LINE_AA);
  }
  cv::putText(img, std::to_string(strokes.size()) + " strokes", {8, 20}, cv::FONT_HERSHEY_SIMPLEX,
              0.5, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
  return img;
}

std::string StrokesSvg(const std::vector<Stroke>& strokes, const PinholeCamera& camera,
                       const std::string& background_png) {
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                    std::to_string(camera.width) + "\" height=\"" + std::to_string(camera.height) +
                    "\" viewBox=\"0 0 " + std::to_string(camera.width) + " " +
                    std::to_string(camera.height) + "\">\n";
  if (!background_png.empty())
    out += "  <image href=\"" + background_png + "\" x=\"0\" y=\"0\" width=\"" +
           std::to_string(camera.width) + "\" height=\"" + std::to_string(camera.height) +
           "\" opacity=\"0.35\"/>\n";
  for (size_t k = 0; k < strokes.size(); ++k) {
    const cv::Scalar c = kStrokeColours[k % std::size(kStrokeColours)];
    char colour[16];
    std::snprintf(colour, sizeof colour, "#%02x%02x%02x", static_cast<int>(c[2]),
                  static_cast<int>(c[1]), static_cast<int>(c[0]));
    out += "  <polyline id=\"stroke" + std::to_string(k) + "\" fill=\"none\" stroke=\"" + colour +
           "\" stroke-width=\"2\" stroke-linecap=\"round\" stroke-linejoin=\"round\" points=\"";
    for (const cv::Vec3d& p : strokes[k].resampled_m) {
      const cv::Point2d px = camera.Project({p[0], p[1], p[2]});
      out += Num(px.x, "%.2f") + "," + Num(px.y, "%.2f") + " ";
    }
    out += "\"/>\n";
  }
  return out + "</svg>\n";
}

}  // namespace depthgrasp
