#include "pipeline/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "calibration/plane_fit.h"
#include "camera/calibration.h"
#include "core/check.h"
#include "core/error.h"
#include "core/files.h"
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
      .That(disparity_distortion == "auto" || disparity_distortion == "on" ||
                disparity_distortion == "off",
            "disparity_distortion", disparity_distortion, "expected auto, on or off")
      .Gt("depth_prior_sigma_px", depth_prior_sigma_px, 0.0)
      .That(depth_prior.empty() || layout == "rgb", "depth_prior", depth_prior,
            "only the rgb layout fits the depth intrinsics from planes")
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
          {"disparity_distortion", disparity_distortion},
          {"depth_prior", OptionalJson(depth_prior)},
          {"depth_prior_sigma_px", depth_prior_sigma_px},
          {"robust_loss", intrinsics.robust_loss},
          {"fix_k3", intrinsics.fix_k3}};
}

namespace {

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

// NNNN-d.pgm files with neither NNNN-c1.png nor NNNN-c1.jpg beside them.
std::vector<fs::path> DepthOnlyImages(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const fs::path& d : Images(dir, "-d.pgm")) {
    const std::string n = d.filename().string();
    const std::string stem = n.substr(0, n.size() - 6);
    if (!fs::exists(dir / (stem + "-c1.png")) && !fs::exists(dir / (stem + "-c1.jpg")))
      out.push_back(d);
  }
  return out;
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

// The images layout's result: one camera's intrinsics and RMS, no depth model.
void WriteIntrinsicsOnly(const fs::path& path, const PinholeCamera& cam, double rms_px) {
  const fs::path yaml = path.string() + ".yaml";  // OpenCV chooses YAML by the name
  {
    cv::FileStorage fs(yaml.string(), cv::FileStorage::WRITE);
    fs << "image_width" << cam.width << "image_height" << cam.height << "camera_matrix"
       << cv::Mat(cam.K()) << "distortion_coefficients" << cam.DistortionMat() << "rms_px"
       << rms_px;
  }
  fs::rename(yaml, path);
}

// The report figure's script: the source tree's, or the installed copy beside
// the program (share/depthgrasp).
fs::path ReportScript() {
  for (const fs::path& p :
       {fs::path(DEPTHGRASP_SOURCE_DIR) / "notebooks-export" / "calibration_report.py",
        ProgramDir().parent_path() / "share" / "depthgrasp" / "calibration_report.py"})
    if (fs::exists(p)) return p;
  return {};
}

std::string Quoted(const fs::path& p) {
  std::string q = "'";
  for (char c : p.string()) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The report's figure at `path` (named `final_name` in messages), drawn with
// matplotlib from the report JSON at `json`; with OpenCV alone when
// matplotlib is missing (with a warning).
void WriteReportFigure(const fs::path& path, const fs::path& json, const CalibrateReport& report,
                       const std::string& final_name) {
  const fs::path png = path.string() + ".png";  // the encoder is chosen by the name
  if (const fs::path script = ReportScript(); !script.empty()) {
    const std::string command = "/usr/bin/python3 " + Quoted(script) + " " + Quoted(json) +
                                " --output " + Quoted(png) + " --name " +
                                Quoted(fs::path(final_name).filename()) + " > /dev/null 2>&1";
    if (std::system(command.c_str()) == 0 && fs::exists(png)) {
      fs::rename(png, path);
      return;
    }
  }
  std::fprintf(stderr,
               "calibrate: warning: %s drawn without matplotlib (Debian's python3-matplotlib "
               "draws the full report)\n",
               final_name.c_str());
  if (!media::WriteImage(png, DrawCalibrationReport(report)))
    throw IoError(final_name + ": cannot write the report figure");
  fs::rename(png, path);
}

// The capture images the layout calibrates from, sorted (NNNN-ir.png,
// NNNN-c1.png|jpg, or every image).
std::vector<fs::path> CaptureImages(const CalibrateOptions& o) {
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
  return files;
}

// The cameras from the boards' corners: the one camera of the images, or with
// the ir layout and RGB images beside the IR ones (NNNN-c1.png|jpg), both
// cameras and the depth-to-RGB pose as one fit.
void FitCameras(const CalibrateOptions& o, const std::vector<fs::path>& files,
                CalibrateReport* report) {
  cv::Size size;
  const std::vector<calibration::View> views =
      FindBoards(files, o.board, "calibrate: finding boards", &size);
  for (const auto& v : views)
    if (v.corners.empty()) report->no_board.push_back(v.name);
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
    report->stereo =
        calibration::CalibrateStereo(views, size, rgb_views, rgb_size, o.board, o.intrinsics,
                                     "IR camera (NNNN-ir.png)", "RGB camera (NNNN-c1 images)");
    report->intrinsics = report->stereo->depth;
  } else {
    report->intrinsics = calibration::CalibrateIntrinsics(views, o.board, size, o.intrinsics);
  }
  report->coverage = CoverageJson(views, report->intrinsics, o.board,
                                  o.layout == "rgb"  ? "RGB camera"
                                  : o.layout == "ir" ? "IR camera"
                                                     : "camera");
}

// The ir layout's calibration: the depth model fitted to the raw depth on the
// boards the IR camera saw (pose-only views too: far boards for the depth fit).
Calibration IrLayoutCalibration(const CalibrateOptions& o, const std::vector<fs::path>& files,
                                CalibrateReport* report) {
  const PinholeCamera& cam = report->intrinsics.camera;
  const BackProjector projector(cam);
  std::vector<calibration::DepthSample> samples;
  for (size_t i = 0; i < files.size(); ++i) {
    const auto& vr = report->intrinsics.views[i];
    if (!vr.used && !vr.pose_only) continue;
    const auto view = DepthBeside(files[i], static_cast<int64_t>(i));
    if (!view) continue;
    const auto s =
        calibration::BoardDepthSamples(view->second, projector, o.board, vr.cam_from_board);
    samples.insert(samples.end(), s.begin(), s.end());
  }
  const calibration::DepthFit fit = calibration::FitDepthModel(samples, o.depth_model);
  report->depth = fit.ToJson();
  Calibration c;
  c.depth_camera = cam;
  if (report->stereo) {
    c.rgb_camera = report->stereo->rgb.camera;
    c.depth_from_rgb = report->stereo->rgb_from_depth.Inverse();
  }
  c.depth_model = std::shared_ptr<DepthModel>(fit.model->Clone());
  c.provenance["source"] = "depthgrasp calibrate --layout ir on " + o.captures.string();
  c.provenance["created"] = IsoTimestampUtc();
  return c;
}

// The rgb layout's calibration: the RGB camera's board poses, and the depth
// camera, its pose and depth model from the panel planes (with depth-only
// views: NNNN-d.pgm with no RGB image beside it).
Calibration RgbLayoutCalibration(const CalibrateOptions& o, const std::vector<fs::path>& files,
                                 CalibrateReport* report) {
  std::vector<calibration::PlaneView> planes;
  for (size_t i = 0; i < files.size(); ++i) {
    const auto& vr = report->intrinsics.views[i];
    if (!vr.used && !vr.pose_only) continue;  // pose-only views: far boards for the depth fit
    auto view = DepthBeside(files[i], static_cast<int64_t>(i));
    if (!view) continue;
    planes.push_back({view->first, std::move(view->second), vr.cam_from_board});
  }
  for (const fs::path& d : DepthOnlyImages(o.captures)) {
    const std::string stem = d.filename().string().substr(0, d.filename().string().size() - 6);
    planes.push_back(
        {stem, ReadDepthPgm(d, ByteOrderMode::kAuto, static_cast<int64_t>(planes.size())).depth,
         std::nullopt});
  }
  std::stable_sort(planes.begin(), planes.end(),
                   [](const auto& a, const auto& b) { return a.name < b.name; });
  calibration::PlaneFitOptions po;
  po.initial = LoadCalibration(o.initial);
  po.disparity_distortion = o.disparity_distortion;
  if (!o.depth_prior.empty()) po.depth_prior = LoadCalibration(o.depth_prior).depth_camera;
  po.depth_prior_sigma_px = o.depth_prior_sigma_px;
  const calibration::PlaneFit fit = calibration::FitDepthFromPlanes(planes, o.board, po);
  report->depth = fit.ToJson();
  Calibration c;
  c.depth_camera = fit.depth_camera;
  c.rgb_camera = report->intrinsics.camera;
  c.depth_from_rgb = fit.depth_from_rgb;
  c.depth_model = std::make_shared<InverseDisparityDepthModel>(fit.c0_per_m, fit.c1_per_m);
  if (fit.distortion)
    c.disparity_distortion = std::make_shared<DisparityDistortion>(*fit.distortion);
  report->notes = fit.notes;
  c.provenance["source"] = "depthgrasp calibrate --layout rgb on " + o.captures.string();
  c.provenance["created"] = IsoTimestampUtc();
  return c;
}

}  // namespace

CalibrateReport RunCalibrate(const CalibrateOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  CheckOutputFree(o.output, o.overwrite);
  const std::vector<fs::path> files = CaptureImages(o);
  CalibrateReport report;
  report.layout = o.layout;
  FitCameras(o, files, &report);

  // The calibration, its report and its figure appear together or not at all.
  const fs::path out_dir = fs::absolute(o.output).parent_path();
  const std::string stem = (out_dir / o.output.stem()).string();
  StagedFiles out({o.output, stem + "_report.json", stem + "_report.png"}, o.overwrite);
  if (o.layout == "ir")
    WriteCalibration(out.staging(0), IrLayoutCalibration(o, files, &report));
  else if (o.layout == "rgb")
    WriteCalibration(out.staging(0), RgbLayoutCalibration(o, files, &report));
  else
    WriteIntrinsicsOnly(out.staging(0), report.intrinsics.camera, report.intrinsics.rms_px);
  const std::vector<std::string> warnings = CaptureWarnings(report);
  report.notes.insert(report.notes.begin(), warnings.begin(), warnings.end());
  nlohmann::json j = SummaryHeader("calibrate", o.ToJson());
  j["report"] = report.ToJson();
  WriteJsonAtomic(out.staging(1), j);
  WriteReportFigure(out.staging(2), out.staging(1), report, stem + "_report.png");
  out.Commit();
  return report;
}

}  // namespace depthgrasp
