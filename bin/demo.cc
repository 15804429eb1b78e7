// `depthgrasp demo`: the whole pipeline on built-in synthetic data.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "bin/command.h"
#include "core/error.h"
#include "core/output.h"
#include "core/version.h"
#include "camera/calibration.h"
#include "pipeline/calibrate.h"
#include "pipeline/convert.h"
#include "pipeline/simulate.h"
#include "pipeline/track.h"
#include "synth/recording.h"

namespace fs = std::filesystem;

namespace depthgrasp::cli {
namespace {

struct DemoOptions {
  fs::path output = "out/demo";
  bool overwrite = false;
  bool figures = true;
};

int RunDemo(const DemoOptions& o) {
  CheckOutputFree(o.output, o.overwrite);
  fs::create_directories(o.output);
  const fs::path rec = o.output / "recording";
  // The sensor is calibrated first, from chessboard captures of the same synthetic
  // Kinect; everything after uses that fitted calibration, not the rendering's truth.
  // 40 views of a 10x7 board at 0.45-2 m, tilted up to 55 degrees: the focal
  // lengths and principal point to about 0.2 px, the depth model over the range.
  std::printf("demo: rendering 40 chessboard captures (IR, RGB and raw depth) with the synthetic Kinect ...\n");
  synth::SynthOptions bo;
  bo.scene = "chessboard";
  bo.frames = 40;
  bo.board.cols = 10;
  bo.board.rows = 7;
  bo.board.min_distance_m = 0.45;
  bo.board.max_distance_m = 2.0;
  bo.board.max_tilt_deg = 55;
  bo.output = o.output / "chessboards";
  bo.overwrite = true;
  synth::RunSynth(bo);
  std::printf("demo: calibrating the depth and RGB cameras, their pose and the depth model from them ...\n");
  CalibrateOptions ko;
  ko.captures = bo.output;
  ko.layout = "ir";
  ko.board.cols = bo.board.cols;
  ko.board.rows = bo.board.rows;
  ko.board.square_m = bo.board.square_m;
  ko.output = o.output / "calibration" / "calibration.yaml";
  ko.overwrite = true;
  fs::create_directories(ko.output.parent_path());
  const CalibrateReport kr = RunCalibrate(ko);
  const Calibration truth = LoadCalibration(bo.calibration);

  std::printf("demo: rendering the paper's pinch experiment with the synthetic Kinect ...\n");
  synth::SynthOptions so;
  so.scene = "pinch";
  so.output = rec;
  so.overwrite = true;
  const synth::SynthSummary ss = synth::RunSynth(so);

  ConvertOptions co;
  co.input = rec;
  co.calibration = ko.output.string();
  co.output = o.output / "clouds";
  co.organized = true;
  co.first_frame = 95;  // one third of a second around the lift
  co.end_frame = 105;
  co.jobs = 0;
  co.overwrite = true;
  const ConvertSummary cs = RunConvert(co);

  TrackOptions to;
  to.input = rec;
  to.calibration = co.calibration;
  to.output = o.output / "track";
  to.outputs.overlay = true;
  to.outputs.overlay_png_every = 30;
  to.overwrite = true;
  const TrackSummary ts = RunTrack(to);

  EvaluateOptions eo;
  eo.track = to.output;
  eo.groundtruth = rec / "groundtruth.csv";
  eo.output = o.output / "evaluate";
  eo.overwrite = true;
  const Evaluation ev = RunEvaluate(eo);

  SimulateOptions mo;
  mo.scenario = fs::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json";
  mo.track = to.output;
  mo.output = o.output / "simulate-track";
  mo.overwrite = true;
  const haptics::GraspSummary mt = RunSimulate(mo);
  mo.track.clear();
  mo.groundtruth = eo.groundtruth;
  mo.output = o.output / "simulate-groundtruth";
  const haptics::GraspSummary mg = RunSimulate(mo);

  std::string figures = "skipped";
  if (o.figures) {
    const fs::path scripts = fs::path(DEPTHGRASP_SOURCE_DIR) / "notebooks-export";
    const fs::path out = o.output / "figures";
    const std::string py = "/usr/bin/python3 ";
    const std::string q = "'";
    const int a = std::system((py + q + (scripts / "paper_figures.py").string() + q + " " + q + (o.output / "simulate-track").string() +
                               q + " --output " + q + out.string() + q + " --label tracker > /dev/null")
                                  .c_str());
    const int b = std::system((py + q + (scripts / "evaluation_figures.py").string() + q + " " + q + eo.output.string() + q +
                               " --output " + q + out.string() + q + " > /dev/null")
                                  .c_str());
    figures = (a == 0 && b == 0) ? out.string() : "failed (needs Debian's python3-matplotlib)";
  }
  const double thumb_max = std::max(mt.max_force_n[0], 0.0), index_max = std::max(mt.max_force_n[1], 0.0);
  WriteJsonAtomic(o.output / "summary.json",
                  {{"tool", "depthgrasp demo"},
                   {"version", kVersion},
                   {"created", IsoTimestampUtc()},
                   {"options", {{"output", o.output.string()}, {"figures", o.figures}}},
                   {"calibration", {{"path", ko.output.string()}, {"report", kr.ToJson()},
                                    {"truth", {{"fx", truth.depth_camera.fx}, {"fy", truth.depth_camera.fy},
                                               {"cx", truth.depth_camera.cx}, {"cy", truth.depth_camera.cy}}}}},
                   {"recording", {{"path", rec.string()}, {"frames", ss.frames}}},
                   {"convert", cs.ToJson()},
                   {"track", ts.ToJson()},
                   {"evaluate", ev.ToJson()},
                   {"simulate_track", mt.ToJson()},
                   {"simulate_groundtruth", mg.ToJson()},
                   {"figures", figures}});
  std::printf("\n");
  const PinholeCamera& fit = kr.intrinsics.camera;
  std::printf("  calibration  %s: %d views, reprojection RMS %.3f px; fx %.2f (truth %.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f)\n",
              ko.output.string().c_str(), static_cast<int>(std::count_if(kr.intrinsics.views.begin(), kr.intrinsics.views.end(),
                                                                          [](const auto& v) { return v.used; })),
              kr.intrinsics.rms_px, fit.fx, truth.depth_camera.fx, fit.fy, truth.depth_camera.fy, fit.cx, truth.depth_camera.cx,
              fit.cy, truth.depth_camera.cy);
  if (kr.stereo && truth.rgb_camera) {
    const PinholeCamera& rc = kr.stereo->rgb.camera;
    const cv::Vec3d t = kr.stereo->rgb_from_depth.Inverse().t, tt = truth.depth_from_rgb.t;
    std::printf("               RGB camera fx %.2f (%.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f); depth_from_rgb "
                "(%.2f, %.2f, %.2f) mm (%.2f, %.2f, %.2f)\n",
                rc.fx, truth.rgb_camera->fx, rc.fy, truth.rgb_camera->fy, rc.cx, truth.rgb_camera->cx, rc.cy, truth.rgb_camera->cy,
                1e3 * t[0], 1e3 * t[1], 1e3 * t[2], 1e3 * tt[0], 1e3 * tt[1], 1e3 * tt[2]);
  }
  if (kr.depth)
    std::printf("               depth model %s, residual RMS %.2f mm against the board planes\n",
                (*kr.depth).value("type", std::string("?")).c_str(), 1e3 * (*kr.depth).value("rms_m", 0.0));
  std::printf("  recording    %s (%lld frames, groundtruth.csv)\n", rec.string().c_str(), static_cast<long long>(ss.frames));
  std::printf("  clouds       %s (%lld frames, organized PCD)\n", co.output.string().c_str(),
              static_cast<long long>(cs.frames_written));
  std::printf("  track        %s (overlay.avi; tracker %.2f ms/frame median)\n", to.output.string().c_str(), ts.cpu_ms_median);
  std::printf("  evaluate     %s: thumb+index error median %.1f mm, p95 %.1f mm, detection %.1f %%, swaps %lld\n",
              eo.output.string().c_str(), ev.tips_3d_mm.median, ev.tips_3d_mm.p95,
              ev.frames_both_tips_visible ? 100.0 * ev.frames_both_tips_detected / ev.frames_both_tips_visible : 0.0,
              static_cast<long long>(ev.identity_swaps));
  std::printf("  simulate     %s: grasp %.1f s, cube up %.1f cm and %.1f cm along x, forces up to %.2f N (thumb) %.2f N (index)\n",
              (o.output / "simulate-track").string().c_str(), mt.grasp_s, 100 * mt.max_lift_m, 100 * mt.displacement_m[0],
              thumb_max, index_max);
  std::printf("               (driven by the ground truth: up %.1f cm, %.1f cm along x; carried, the cube moved %.1f mm in the hand)\n",
              100 * mg.max_lift_m, 100 * mg.displacement_m[0], 1e3 * mg.follow_error_max_m.value_or(NAN));
  std::printf("  figures      %s\n", figures.c_str());
  std::printf("demo: done; summary in %s\n", (o.output / "summary.json").string().c_str());
  return 0;
}

}  // namespace

Command DemoCommand() {
  return {"demo", "Run the whole pipeline on built-in synthetic data: chessboards, calibrate, synth, convert, track, evaluate, simulate, figures",
          [](CLI::App* app) -> std::function<int()> {
            auto o = std::make_shared<DemoOptions>();
            app->add_option("--output,-o", o->output, "output folder")->capture_default_str();
            app->add_flag("--overwrite", o->overwrite, "replace an existing output folder");
            app->add_flag("!--no-figures", o->figures, "skip the Python figures");
            return [o] { return RunDemo(*o); };
          }};
}

}  // namespace depthgrasp::cli
