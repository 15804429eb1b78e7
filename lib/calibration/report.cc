#include "calibration/report.h"

#include "calibration/depth_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace depthgrasp {

nlohmann::json CalibrateReport::ToJson() const {
  nlohmann::json j = {{"layout", layout},
                      {"intrinsics", intrinsics.ToJson()},
                      {"views_without_board", no_board},
                      {"notes", notes}};
  if (!coverage.is_null()) j["coverage"] = coverage;
  if (stereo) j["stereo"] = stereo->ToJson();
  if (depth) j["depth_model"] = *depth;
  return j;
}

std::string CalibrateReport::BriefReport() const {
  char buf[400];
  const auto& c = intrinsics.camera;
  int used = 0;
  int pose_only = 0;
  for (const auto& v : intrinsics.views) used += v.used ? 1 : 0, pose_only += v.pose_only ? 1 : 0;
  std::snprintf(buf, sizeof buf,
                "calibrate: %d of %zu views used, reprojection RMS %.3f px, %sfx %.2f fy %.2f cx "
                "%.2f cy %.2f",
                used, intrinsics.views.size(), intrinsics.rms_px,
                layout == "rgb" ? "RGB camera " : "", c.fx, c.fy, c.cx, c.cy);
  std::string s = buf;
  if (stereo) {
    const auto& rc = stereo->rgb.camera;
    const cv::Vec3d t = stereo->rgb_from_depth.Inverse().t;
    std::snprintf(buf, sizeof buf,
                  "; RGB camera from %d shared views, fx %.2f fy %.2f cx %.2f cy %.2f, "
                  "depth_from_rgb translation (%.1f, %.1f, %.1f) mm",
                  stereo->shared_views, rc.fx, rc.fy, rc.cx, rc.cy, 1e3 * t[0], 1e3 * t[1],
                  1e3 * t[2]);
    s += buf;
  }
  if (pose_only > 0)
    s += "; " + std::to_string(pose_only) +
         " more views with boards too small for the intrinsics give the depth fit their poses";
  if (layout == "rgb" && depth) {  // the depth camera from the panel planes
    const auto& d = (*depth)["depth_camera"];
    const auto& t = (*depth)["depth_from_rgb"]["translation_m"];
    std::snprintf(buf, sizeof buf,
                  "; depth camera from the panel planes fx %.2f fy %.2f cx %.2f cy %.2f, "
                  "depth_from_rgb translation (%.1f, %.1f, %.1f) mm",
                  d["fx"].get<double>(), d["fy"].get<double>(), d["cx"].get<double>(),
                  d["cy"].get<double>(), 1e3 * t[0].get<double>(), 1e3 * t[1].get<double>(),
                  1e3 * t[2].get<double>());
    s += buf;
  }
  if (depth) {
    std::snprintf(buf, sizeof buf, "; depth model %s, residual RMS %.2f mm over %lld pixels",
                  (*depth)["type"].get<std::string>().c_str(),
                  1e3 * (*depth)["rms_m"].get<double>(),
                  static_cast<long long>((*depth)["samples"].get<int64_t>()));
    s += buf;
  }
  return s;
}

namespace {

void ReportText(cv::Mat3b& img, const std::string& s, cv::Point at, double scale = 0.45) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 1, cv::LINE_AA);
}

template <typename... T>
std::string Format(const char* f, T... v) {
  char line[256];
  std::snprintf(line, sizeof line, f, v...);
  return std::string(line);
}

std::string TranslationLine(double tx, double ty, double tz, double sx, double sy, double sz) {
  return Format("depth_from_rgb translation (%.2f, %.2f, %.2f) mm +- (%.3f, %.3f, %.3f) mm",
                1e3 * tx, 1e3 * ty, 1e3 * tz, 1e3 * sx, 1e3 * sy, 1e3 * sz);
}

std::vector<std::string> CameraLines(const std::string& name, const PinholeCamera& c,
                                     const std::array<double, 9>& sd, bool distortion) {
  std::vector<std::string> out = {
      Format("%sfx %.2f +- %.2f   fy %.2f +- %.2f   cx %.2f +- %.2f   cy %.2f +- %.2f px",
             name.c_str(), c.fx, sd[0], c.fy, sd[1], c.cx, sd[2], c.cy, sd[3])};
  if (distortion)
    out.push_back(Format("k1 %.4f +- %.4f   k2 %.4f +- %.4f   p1 %.5f   p2 %.5f   k3 %.4f +- %.4f",
                         c.distortion[0], sd[4], c.distortion[1], sd[5], c.distortion[2],
                         c.distortion[3], c.distortion[4], sd[8]));
  return out;
}

// The headline numbers, a line each, with their standard deviations.
std::vector<std::string> HeadlineLines(const CalibrateReport& r) {
  const std::string first = r.layout == "rgb" ? "RGB camera: " : r.stereo ? "depth camera: " : "";
  std::vector<std::string> lines =
      CameraLines(first, r.intrinsics.camera, r.intrinsics.stddev, true);
  if (r.stereo) {
    const auto more =
        CameraLines("RGB camera: ", r.stereo->rgb.camera, r.stereo->rgb.stddev, false);
    lines.insert(lines.end(), more.begin(), more.end());
    const auto& es = r.stereo->extrinsic_stddev;
    const cv::Vec3d t = r.stereo->rgb_from_depth.Inverse().t;
    lines.push_back(TranslationLine(t[0], t[1], t[2], es[3], es[4], es[5]));
  }
  if (r.layout == "rgb" && r.depth) {  // the depth camera from the panel planes
    const auto& d = (*r.depth)["depth_camera"];
    const auto& sd = (*r.depth)["stddev"];
    const auto& t = (*r.depth)["depth_from_rgb"]["translation_m"];
    auto v = [](const nlohmann::json& j, const char* k) { return j.value(k, 0.0); };
    lines.push_back(
        Format("depth camera (planes): fx %.2f +- %.2f   fy %.2f +- %.2f   cx %.2f +- %.2f   cy "
               "%.2f +- %.2f px",
               v(d, "fx"), v(sd, "fx"), v(d, "fy"), v(sd, "fy"), v(d, "cx"), v(sd, "cx"),
               v(d, "cy"), v(sd, "cy")));
    lines.push_back(TranslationLine(t[0].get<double>(), t[1].get<double>(), t[2].get<double>(),
                                    v(sd, "tx_m"), v(sd, "ty_m"), v(sd, "tz_m")));
  }
  return lines;
}

// Bars from (x0, y0) up: used views, views giving only their pose (boards too
// small), rejected views and views without a board.
void DrawViewBars(const CalibrateReport& r, int x0, int y0, int w, cv::Mat3b& img) {
  const auto& views = r.intrinsics.views;
  double max_rms = 0.05;
  for (const auto& v : views) max_rms = std::max(max_rms, v.rms_px);
  const int bw = std::max(4, (w / 2 - 80) / std::max<int>(1, static_cast<int>(views.size())));
  ReportText(img, "per-view reprojection RMS (px)", {x0, 25}, 0.5);
  const std::set<std::string> no_board(r.no_board.begin(), r.no_board.end());
  bool any_pose_only = false, any_rejected = false, any_missing = false;
  for (size_t i = 0; i < views.size(); ++i) {
    const bool missing = no_board.count(views[i].name) > 0;  // a short grey stub: no RMS
    const int bh = missing ? 6 : static_cast<int>(250 * views[i].rms_px / max_rms);
    const cv::Scalar colour = views[i].used        ? cv::Scalar(200, 120, 40)
                              : missing            ? cv::Scalar(160, 160, 160)
                              : views[i].pose_only ? cv::Scalar(0, 160, 255)
                                                   : cv::Scalar(40, 40, 220);
    any_pose_only |= !views[i].used && views[i].pose_only;
    any_missing |= missing;
    any_rejected |= !views[i].used && !views[i].pose_only && !missing;
    cv::rectangle(img, {x0 + static_cast<int>(i) * bw, y0 - bh},
                  {x0 + static_cast<int>(i + 1) * bw - 2, y0}, colour, -1);
  }
  std::string legend = Format("max %.3f px", max_rms);
  if (any_rejected) legend += "; red: rejected";
  if (any_pose_only) legend += "; orange: pose only (board too small)";
  if (any_missing) legend += "; grey: no board found";
  ReportText(img, legend, {x0, y0 + 25});
}

// The depth residual against distance, on an axis from 0 to the farthest bin,
// in the image's right half above y0.
void DrawDepthResiduals(const nlohmann::json& depth, int y0, int w, cv::Mat3b& img) {
  const auto& bins = depth["rms_by_distance"];
  double max_res = 1e-3, max_z = 0.5;
  for (const auto& b : bins)
    max_res = std::max(max_res, b["rms_m"].get<double>()),
    max_z = std::max(max_z, b["z_m"].get<double>());
  max_z = 0.5 * std::ceil(max_z / 0.5 + 0.25);
  const int x1 = w / 2 + 30, x2 = w - 30;
  auto at = [&](double z, double res) {
    return cv::Point(x1 + static_cast<int>(z / max_z * (x2 - x1)),
                     y0 - static_cast<int>(230 * res / max_res));
  };
  ReportText(img, "depth residual RMS (mm) against distance (m)", {x1, 25}, 0.5);
  cv::line(img, {x1, y0}, {x2, y0}, {0, 0, 0});
  for (double z = 0; z <= max_z + 1e-9; z += 0.5) {
    const int x = at(z, 0).x;
    cv::line(img, {x, y0}, {x, y0 + 5}, {0, 0, 0});
    ReportText(img, Format("%.1f", z), {x - 10, y0 + 20}, 0.4);
  }
  std::optional<cv::Point> last;
  for (const auto& b : bins) {
    const double z = b["z_m"].get<double>(), res = b["rms_m"].get<double>();
    const cv::Point p = at(z, res);
    if (last) cv::line(img, *last, p, {40, 150, 40}, 1, cv::LINE_AA);
    last = p;
    cv::circle(img, p, 4, {40, 150, 40}, -1, cv::LINE_AA);
    ReportText(img, Format("%.1f", 1e3 * res), p + cv::Point(-10, -9), 0.38);
  }
}

}  // namespace

cv::Mat3b DrawCalibrationReport(const CalibrateReport& r) {
  const std::vector<std::string> lines = HeadlineLines(r);
  const int w = 900, y0 = 300, x0 = 50;
  cv::Mat3b img(y0 + 50 + 25 * static_cast<int>(lines.size()), w, cv::Vec3b(255, 255, 255));
  for (size_t i = 0; i < lines.size(); ++i)
    ReportText(img, lines[i], {x0, y0 + 55 + 25 * static_cast<int>(i)});
  DrawViewBars(r, x0, y0, w, img);
  if (r.depth) DrawDepthResiduals(*r.depth, y0, w, img);
  return img;
}

namespace {
double Round3(double v) { return std::round(v * 1000.0) / 1000.0; }
}  // namespace

nlohmann::json CoverageJson(const std::vector<calibration::View>& views,
                            const calibration::IntrinsicsResult& r,
                            const calibration::BoardSpec& board, const std::string& camera) {
  const std::vector<cv::Point3f> obj = board.ObjectPoints();
  nlohmann::json out = {{"camera", camera},
                        {"width", r.camera.width},
                        {"height", r.camera.height},
                        {"views", nlohmann::json::array()}};
  for (size_t i = 0; i < views.size() && i < r.views.size(); ++i) {
    const auto& c = views[i].corners;
    if (c.size() != obj.size()) continue;
    const calibration::ViewResult& vr = r.views[i];
    std::vector<cv::Point2f> predicted;
    const cv::Vec3d rvec = vr.cam_from_board.AngleAxis();
    cv::projectPoints(obj, rvec, vr.cam_from_board.t, cv::Mat(r.camera.K()),
                      r.camera.DistortionMat(), predicted);
    std::vector<double> corners, residuals;
    for (size_t k = 0; k < c.size(); ++k) {
      corners.push_back(Round3(c[k].x)), corners.push_back(Round3(c[k].y));
      residuals.push_back(Round3(c[k].x - predicted[k].x));
      residuals.push_back(Round3(c[k].y - predicted[k].y));
    }
    out["views"].push_back({{"name", views[i].name},
                            {"used", vr.used},
                            {"pose_only", vr.pose_only},
                            {"corners", corners},
                            {"residuals", residuals}});
  }
  return out;
}

std::vector<std::string> CaptureWarnings(const CalibrateReport& report) {
  std::vector<std::string> w;
  int used = 0;
  for (const auto& v : report.intrinsics.views) used += v.used ? 1 : 0;
  if (used < 10)
    w.push_back("only " + std::to_string(used) +
                " views fit the intrinsics: 10-20 views at varied distances and tilts give "
                "stable focal lengths and distortion");
  if (report.coverage.is_object()) {
    // The outer tenth of the image on each side: without a corner there, the
    // lens distortion at that edge is extrapolated from the middle.
    const double width = report.coverage["width"].get<double>(),
                 height = report.coverage["height"].get<double>();
    double min_u = width, max_u = 0, min_v = height, max_v = 0;
    for (const auto& v : report.coverage["views"]) {
      if (!v["used"].get<bool>()) continue;
      const auto& c = v["corners"];
      for (size_t k = 0; k + 1 < c.size(); k += 2) {
        const double u = c[k].get<double>(), y = c[k + 1].get<double>();
        min_u = std::min(min_u, u), max_u = std::max(max_u, u);
        min_v = std::min(min_v, y), max_v = std::max(max_v, y);
      }
    }
    std::vector<std::string> edges;
    if (min_u > 0.1 * width) edges.push_back("left");
    if (max_u < 0.9 * width) edges.push_back("right");
    if (min_v > 0.1 * height) edges.push_back("top");
    if (max_v < 0.9 * height) edges.push_back("bottom");
    if (!edges.empty()) {
      std::string list;
      for (size_t k = 0; k < edges.size(); ++k)
        list += (k ? (k + 1 == edges.size() ? " and " : ", ") : "") + edges[k];
      w.push_back("no corner was seen near the " + list + " edge" + (edges.size() > 1 ? "s" : "") +
                  " of the " + report.coverage["camera"].get<std::string>() +
                  " image (within a tenth of it): the lens distortion there is extrapolated; "
                  "capture boards near those edges");
    }
  }
  if (report.depth && report.depth->contains("rms_by_distance") &&
      !(*report.depth)["rms_by_distance"].empty()) {
    const auto& bins = (*report.depth)["rms_by_distance"];
    const double near = bins.front()["z_m"].get<double>() - 0.5 * calibration::kRmsBinWidthM;
    const double far = bins.back()["z_m"].get<double>() + 0.5 * calibration::kRmsBinWidthM;
    if (near > 0.75 || far < 2.0) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "the depth views cover %.2f-%.2f m only: the depth model is extrapolated "
                    "beyond; a hand tracker at 0.5-1 m needs views there, a room scan 1-3.5 m",
                    near, far);
      w.push_back(buf);
    }
  }
  return w;
}

}  // namespace depthgrasp
