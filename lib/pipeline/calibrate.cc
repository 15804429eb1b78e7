#include "pipeline/calibrate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include <opencv2/imgproc.hpp>

#include "calibration/plane_fit.h"
#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/media.h"
#include "core/output.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "io/pgm_source.h"
#include "io/pnm.h"

namespace fs = std::filesystem;

namespace depthgrasp {

bool CalibrateOptions::Check(std::string* error) const {
  OptionCheck c("calibrate", error);
  c.Required("captures", captures.string())
      .Required("output", output.string())
      .That(layout == "ir" || layout == "rgb" || layout == "images", "layout", layout,
            "expected ir, rgb or images")
      .That(layout != "rgb" || depth_model == "inverse_disparity", "depth_model", depth_model,
            "the rgb layout fits inverse_disparity")
      .That(depth_model == "inverse_disparity" || depth_model == "tangent", "depth_model",
            depth_model, "expected inverse_disparity or tangent")
      .Nested(c.ok() && board.Check(error));
  return c.ok();
}

nlohmann::json CalibrateOptions::ToJson() const {
  return {{"captures", captures.string()},
          {"layout", layout},
          {"board", {{"cols", board.cols}, {"rows", board.rows}, {"square_m", board.square_m}}},
          {"output", output.string()},
          {"depth_model", depth_model},
          {"initial", initial},
          {"robust_loss", intrinsics.robust_loss},
          {"fix_k3", intrinsics.fix_k3}};
}

nlohmann::json CalibrateReport::ToJson() const {
  nlohmann::json j = {{"intrinsics", intrinsics.ToJson()}, {"views_without_board", no_board}};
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

// Per-view RMS bars, the fitted parameters with their standard deviations and,
// when a depth model was fitted, its residual against distance.
cv::Mat3b DrawReport(const CalibrateReport& r) {
  auto text = [](cv::Mat3b& img, const std::string& s, cv::Point at, double scale = 0.45) {
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 1, cv::LINE_AA);
  };
  auto format = [](const char* f, auto... v) {
    char line[256];
    std::snprintf(line, sizeof line, f, v...);
    return std::string(line);
  };
  auto translation_line = [&](double tx, double ty, double tz, double sx, double sy, double sz) {
    return format("depth_from_rgb translation (%.2f, %.2f, %.2f) mm +- (%.3f, %.3f, %.3f) mm",
                  1e3 * tx, 1e3 * ty, 1e3 * tz, 1e3 * sx, 1e3 * sy, 1e3 * sz);
  };
  auto camera_lines = [&](const std::string& name, const PinholeCamera& c,
                          const std::array<double, 9>& sd, bool distortion) {
    std::vector<std::string> out = {
        format("%sfx %.2f +- %.2f   fy %.2f +- %.2f   cx %.2f +- %.2f   cy %.2f +- %.2f px",
               name.c_str(), c.fx, sd[0], c.fy, sd[1], c.cx, sd[2], c.cy, sd[3])};
    if (distortion)
      out.push_back(
          format("k1 %.4f +- %.4f   k2 %.4f +- %.4f   p1 %.5f   p2 %.5f   k3 %.4f +- %.4f",
                 c.distortion[0], sd[4], c.distortion[1], sd[5], c.distortion[2], c.distortion[3],
                 c.distortion[4], sd[8]));
    return out;
  };
  const std::string first = r.layout == "rgb" ? "RGB camera: " : r.stereo ? "depth camera: " : "";
  std::vector<std::string> lines =
      camera_lines(first, r.intrinsics.camera, r.intrinsics.stddev, true);
  if (r.stereo) {
    const auto more =
        camera_lines("RGB camera: ", r.stereo->rgb.camera, r.stereo->rgb.stddev, false);
    lines.insert(lines.end(), more.begin(), more.end());
    const auto& es = r.stereo->extrinsic_stddev;
    const cv::Vec3d t = r.stereo->rgb_from_depth.Inverse().t;
    lines.push_back(translation_line(t[0], t[1], t[2], es[3], es[4], es[5]));
  }
  if (r.layout == "rgb" && r.depth) {  // the depth camera from the panel planes
    const auto& d = (*r.depth)["depth_camera"];
    const auto& sd = (*r.depth)["stddev"];
    const auto& t = (*r.depth)["depth_from_rgb"]["translation_m"];
    auto v = [](const nlohmann::json& j, const char* k) { return j.value(k, 0.0); };
    lines.push_back(
        format("depth camera (planes): fx %.2f +- %.2f   fy %.2f +- %.2f   cx %.2f +- %.2f   cy "
               "%.2f +- %.2f px",
               v(d, "fx"), v(sd, "fx"), v(d, "fy"), v(sd, "fy"), v(d, "cx"), v(sd, "cx"),
               v(d, "cy"), v(sd, "cy")));
    lines.push_back(translation_line(t[0].get<double>(), t[1].get<double>(), t[2].get<double>(),
                                     v(sd, "tx_m"), v(sd, "ty_m"), v(sd, "tz_m")));
  }
  const int w = 900, y0 = 300;
  cv::Mat3b img(y0 + 50 + 25 * static_cast<int>(lines.size()), w, cv::Vec3b(255, 255, 255));
  const int x0 = 50;
  for (size_t i = 0; i < lines.size(); ++i)
    text(img, lines[i], {x0, y0 + 55 + 25 * static_cast<int>(i)});

  // Bars: used views, views giving only their pose (boards too small), rejected
  // views and views without a board.
  const auto& views = r.intrinsics.views;
  double max_rms = 0.05;
  for (const auto& v : views) max_rms = std::max(max_rms, v.rms_px);
  const int bw = std::max(4, (w / 2 - 80) / std::max<int>(1, static_cast<int>(views.size())));
  text(img, "per-view reprojection RMS (px)", {x0, 25}, 0.5);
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
  std::string legend = format("max %.3f px", max_rms);
  if (any_rejected) legend += "; red: rejected";
  if (any_pose_only) legend += "; orange: pose only (board too small)";
  if (any_missing) legend += "; grey: no board found";
  text(img, legend, {x0, y0 + 25});

  // Depth residual against distance, on an axis from 0 to the farthest bin.
  if (r.depth) {
    const auto& bins = (*r.depth)["rms_by_distance"];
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
    text(img, "depth residual RMS (mm) against distance (m)", {x1, 25}, 0.5);
    cv::line(img, {x1, y0}, {x2, y0}, {0, 0, 0});
    for (double z = 0; z <= max_z + 1e-9; z += 0.5) {
      const int x = at(z, 0).x;
      cv::line(img, {x, y0}, {x, y0 + 5}, {0, 0, 0});
      text(img, format("%.1f", z), {x - 10, y0 + 20}, 0.4);
    }
    std::optional<cv::Point> last;
    for (const auto& b : bins) {
      const double z = b["z_m"].get<double>(), res = b["rms_m"].get<double>();
      const cv::Point p = at(z, res);
      if (last) cv::line(img, *last, p, {40, 150, 40}, 1, cv::LINE_AA);
      last = p;
      cv::circle(img, p, 4, {40, 150, 40}, -1, cv::LINE_AA);
      text(img, format("%.1f", 1e3 * res), p + cv::Point(-10, -9), 0.38);
    }
  }
  return img;
}

std::vector<fs::path> Images(const fs::path& dir, const std::string& suffix) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file()) continue;
    if (!suffix.empty()
            ? n.size() > suffix.size() &&
                  n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0
            : (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".pgm"))
      out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// A view's stem: NNNN of NNNN-ir.png, NNNN-c1.png or NNNN-c1.jpg (the same length).
std::string ViewStem(const fs::path& image) {
  const std::string name = image.filename().string();
  return name.substr(0, name.size() - std::string("-ir.png").size());
}

// The raw depth captured with an image NNNN-ir.png or NNNN-c1.png|jpg: NNNN-d.pgm
// beside it, with the view's stem; none when the view has no depth.
std::optional<std::pair<std::string, cv::Mat1w>> DepthBeside(const fs::path& image, int64_t index) {
  const std::string stem = ViewStem(image);
  const fs::path d = image.parent_path() / (stem + "-d.pgm");
  if (!fs::exists(d)) return std::nullopt;
  return std::make_pair(stem, ReadDepthPgm(d, ByteOrderMode::kAuto, index).depth);
}

// Boards in every image, found in parallel; an empty path is a view without
// this image. Every image must have the first one's size.
std::vector<calibration::View> FindBoards(const std::vector<fs::path>& files,
                                          const calibration::BoardSpec& board,
                                          const std::string& label, cv::Size* size) {
  std::vector<calibration::View> views(files.size());
  std::vector<cv::Size> sizes(files.size());
  Progress progress(label, static_cast<int64_t>(files.size()));
  ParallelFor(static_cast<int64_t>(files.size()), 0, [&](int64_t i) {
    ThrowIfInterrupted();
    const fs::path& f = files[static_cast<size_t>(i)];
    if (!f.empty()) {
      const cv::Mat img = media::ReadImage(f, media::ImageMode::kGray);
      if (img.empty()) throw DataError({f.string()}, "cannot decode image");
      sizes[static_cast<size_t>(i)] = img.size();
      views[static_cast<size_t>(i)] = {f.filename().string(),
                                       calibration::DetectChessboard(img, board)};
    }
    progress.Advance();
  });
  progress.Finish();
  *size = {};
  for (size_t i = 0; i < files.size(); ++i) {
    if (files[i].empty()) continue;
    if (size->area() == 0) *size = sizes[i];
    if (sizes[i] != *size)
      throw DataError({files[i].string()}, "image is " + std::to_string(sizes[i].width) + "x" +
                                               std::to_string(sizes[i].height) + ", the others " +
                                               std::to_string(size->width) + "x" +
                                               std::to_string(size->height));
  }
  return views;
}

}  // namespace

CalibrateReport RunCalibrate(const CalibrateOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  CheckOutputFree(o.output, o.overwrite);
  if (!fs::is_directory(o.captures))
    throw DataError({o.captures.string()}, "not a folder of captures");
  std::vector<fs::path> files;
  if (o.layout == "rgb") {
    files = Images(o.captures, "-c1.png");
    const std::vector<fs::path> jpg = Images(o.captures, "-c1.jpg");
    files.insert(files.end(), jpg.begin(), jpg.end());
    std::sort(files.begin(), files.end());
  } else {
    files = Images(o.captures, o.layout == "ir" ? "-ir.png" : "");
  }
  if (files.empty())
    throw DataError({o.captures.string()}, o.layout == "ir" ? "no NNNN-ir.png images (layout ir)"
                                           : o.layout == "rgb"
                                               ? "no NNNN-c1.png or NNNN-c1.jpg images (layout rgb)"
                                               : "no images (layout images)");
  CalibrateReport report;
  report.layout = o.layout;
  cv::Size size;
  const std::vector<calibration::View> views =
      FindBoards(files, o.board, "calibrate: finding boards", &size);
  for (const auto& v : views)
    if (v.corners.empty()) report.no_board.push_back(v.name);
  // The ir layout with RGB images beside the IR ones (NNNN-c1.png|jpg): both
  // cameras and the depth-to-RGB pose from the corners, as one fit.
  std::vector<fs::path> rgb_files;
  if (o.layout == "ir")
    for (const fs::path& f : files) {
      fs::path c = f.parent_path() / (ViewStem(f) + "-c1.png");
      if (!fs::exists(c)) c = f.parent_path() / (ViewStem(f) + "-c1.jpg");
      rgb_files.push_back(fs::exists(c) ? c : fs::path());
    }
  const bool stereo =
      std::any_of(rgb_files.begin(), rgb_files.end(), [](const fs::path& p) { return !p.empty(); });
  if (stereo) {
    cv::Size rgb_size;
    const std::vector<calibration::View> rgb_views =
        FindBoards(rgb_files, o.board, "calibrate: finding boards (RGB)", &rgb_size);
    report.stereo =
        calibration::CalibrateStereo(views, size, rgb_views, rgb_size, o.board, o.intrinsics,
                                     "IR camera (NNNN-ir.png)", "RGB camera (NNNN-c1 images)");
    report.intrinsics = report.stereo->depth;
  } else {
    report.intrinsics = calibration::CalibrateIntrinsics(views, o.board, size, o.intrinsics);
  }
  const PinholeCamera cam = report.intrinsics.camera;

  const fs::path out_dir = fs::absolute(o.output).parent_path();
  fs::create_directories(out_dir);
  if (o.layout == "ir") {
    const BackProjector projector(cam);
    std::vector<calibration::DepthSample> samples;
    for (size_t i = 0; i < files.size(); ++i) {
      const auto& vr = report.intrinsics.views[i];
      if (!vr.used && !vr.pose_only) continue;  // pose-only views: far boards for the depth fit
      const auto view = DepthBeside(files[i], static_cast<int64_t>(i));
      if (!view) continue;
      const auto s =
          calibration::BoardDepthSamples(view->second, projector, o.board, vr.cam_from_board);
      samples.insert(samples.end(), s.begin(), s.end());
    }
    const calibration::DepthFit fit = calibration::FitDepthModel(samples, o.depth_model);
    report.depth = fit.ToJson();
    Calibration c;
    c.depth_camera = cam;
    if (report.stereo) {
      c.rgb_camera = report.stereo->rgb.camera;
      c.depth_from_rgb = report.stereo->rgb_from_depth.Inverse();
    }
    c.depth_model = std::shared_ptr<DepthModel>(fit.model->Clone());
    c.provenance["source"] = "depthgrasp calibrate --layout ir on " + o.captures.string();
    c.provenance["created"] = IsoTimestampUtc();
    WriteCalibration(o.output, c);
  } else if (o.layout == "rgb") {
    // The RGB camera's board poses; the depth camera from the panel planes.
    std::vector<calibration::PlaneView> planes;
    for (size_t i = 0; i < files.size(); ++i) {
      const auto& vr = report.intrinsics.views[i];
      if (!vr.used && !vr.pose_only) continue;  // pose-only views: far boards for the depth fit
      auto view = DepthBeside(files[i], static_cast<int64_t>(i));
      if (!view) continue;
      planes.push_back({view->first, std::move(view->second), vr.cam_from_board});
    }
    calibration::PlaneFitOptions po;
    po.initial = LoadCalibration(o.initial);
    const calibration::PlaneFit fit = calibration::FitDepthFromPlanes(planes, o.board, po);
    report.depth = fit.ToJson();
    Calibration c;
    c.depth_camera = fit.depth_camera;
    c.rgb_camera = cam;
    c.depth_from_rgb = fit.depth_from_rgb;
    c.depth_model = std::make_shared<InverseDisparityDepthModel>(fit.c0_per_m, fit.c1_per_m);
    c.provenance["source"] = "depthgrasp calibrate --layout rgb on " + o.captures.string();
    c.provenance["created"] = IsoTimestampUtc();
    WriteCalibration(o.output, c);
  } else {
    const fs::path tmp = o.output.string() + ".tmp.yaml";
    {
      cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
      fs << "image_width" << cam.width << "image_height" << cam.height << "camera_matrix"
         << cv::Mat(cam.K()) << "distortion_coefficients" << cam.DistortionMat() << "rms_px"
         << report.intrinsics.rms_px;
    }
    fs::rename(tmp, o.output);
  }
  const std::string stem = (out_dir / o.output.stem()).string();
  nlohmann::json j = SummaryHeader("calibrate", o.ToJson());
  j["report"] = report.ToJson();
  WriteJsonAtomic(stem + "_report.json", j);
  const std::string png = stem + "_report.png", png_tmp = stem + "_report.tmp.png";
  if (!media::WriteImage(png_tmp, DrawReport(report)))
    throw DataError({png_tmp}, "cannot write the report figure");
  fs::rename(png_tmp, png);
  return report;
}

}  // namespace depthgrasp
