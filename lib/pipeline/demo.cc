#include "pipeline/demo.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/files.h"
#include "core/output.h"
#include "pipeline/simulate.h"
#include "synth/recording.h"

namespace fs = std::filesystem;

namespace depthgrasp {
namespace {

void Stage(const DemoOptions& o, const std::string& what) {
  if (o.on_stage) o.on_stage(what);
}

// 40 views of a 10x7 board at 0.45-2 m, tilted up to 55 degrees, from the
// synthetic Kinect: the focal lengths and principal point to about 0.2 px,
// the depth model over the range. Everything after uses the fitted calibration.
void CalibrateSensor(const DemoOptions& o, DemoSummary* d) {
  Stage(o, "rendering 40 chessboard captures (IR, RGB and raw depth) with the synthetic Kinect");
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
  Stage(o, "calibrating the depth and RGB cameras, their pose and the depth model from them");
  CalibrateOptions ko;
  ko.captures = bo.output;
  ko.layout = "ir";
  ko.board.cols = bo.board.cols;
  ko.board.rows = bo.board.rows;
  ko.board.square_m = bo.board.square_m;
  ko.output = o.output / "calibration" / "calibration.yaml";
  ko.overwrite = true;
  fs::create_directories(ko.output.parent_path());
  d->calibration = RunCalibrate(ko);
  d->calibration_file = ko.output;
  d->truth = LoadCalibration(bo.calibration);
}

// The paper's pinch experiment through the fitted calibration: rendered,
// converted (a third of a second around the lift), tracked and scored.
void TrackPinch(const DemoOptions& o, DemoSummary* d) {
  Stage(o, "rendering the paper's pinch experiment with the synthetic Kinect");
  synth::SynthOptions so;
  so.scene = "pinch";
  so.output = d->recording = o.output / "recording";
  so.overwrite = true;
  d->recording_frames = synth::RunSynth(so).frames;

  ConvertOptions co;
  co.input = d->recording;
  co.calibration = d->calibration_file.string();
  co.output = d->clouds = o.output / "clouds";
  co.organized = true;
  co.first_frame = 95;
  co.end_frame = 105;
  co.jobs = 0;
  co.overwrite = true;
  d->convert = RunConvert(co);

  TrackOptions to;
  to.input = d->recording;
  to.calibration = co.calibration;
  to.output = d->track = o.output / "track";
  to.outputs.overlay = true;
  to.outputs.overlay_png_every = 30;
  to.overwrite = true;
  d->tracking = RunTrack(to);

  EvaluateOptions eo;
  eo.track = d->track;
  eo.groundtruth = d->recording / "groundtruth.csv";
  eo.output = d->evaluate = o.output / "evaluate";
  eo.overwrite = true;
  d->evaluation = RunEvaluate(eo);
}

// The grasp driven by the tracked fingertips and, for comparison, by the truth.
void SimulateGrasps(const DemoOptions& o, DemoSummary* d) {
  SimulateOptions mo;
  mo.scenario = fs::path(DEPTHGRASP_SOURCE_DIR) / "scenarios" / "paper-pinch.json";
  mo.track = d->track;
  mo.output = d->simulate_track = o.output / "simulate-track";
  mo.overwrite = true;
  d->from_track = RunSimulate(mo);
  mo.track.clear();
  mo.groundtruth = d->recording / "groundtruth.csv";
  mo.output = d->simulate_groundtruth = o.output / "simulate-groundtruth";
  d->from_groundtruth = RunSimulate(mo);
}

// The notebooks of notebooks-export/, each in a fresh interpreter, on the demo's
// outputs: the paper's Figures 8-11, the tracker's error figures, the
// calibration report and the clouds' overview. They read the files the steps
// wrote through the Python package's readers (the build tree's, beside the
// program in ../python, or the installed one), which never load the library.
std::string DrawFigures(const DemoOptions& o, const DemoSummary& d) {
  if (!o.figures) return "skipped";
  const fs::path scripts = fs::path(DEPTHGRASP_SOURCE_DIR) / "notebooks-export";
  const fs::path out = o.output / "figures";
  auto q = [](const fs::path& p) { return "'" + p.string() + "'"; };
  std::string env;
  if (const fs::path module = ProgramDir().parent_path() / "python";
      fs::exists(module / "depthgrasp" / "__init__.py"))
    env = "PYTHONPATH=" + q(module) + "${PYTHONPATH:+:$PYTHONPATH} ";
  const std::vector<std::pair<std::string, std::string>> notebooks = {
      {"paper_figures.py", q(d.simulate_track) + " --output " + q(out) + " --label tracker"},
      {"evaluation_figures.py", q(d.evaluate) + " --output " + q(out)},
      {"calibration_report.py",
       q(d.calibration_file.parent_path() / (d.calibration_file.stem().string() + "_report.json")) +
           " --output " + q(out)},
      {"convert_overview.py", q(d.clouds) + " --output " + q(out / "convert_overview.png")}};
  std::string failed;
  for (const auto& [script, args] : notebooks) {
    const std::string command =
        env + "/usr/bin/python3 " + q(scripts / script) + " " + args + " > /dev/null";
    if (std::system(command.c_str()) != 0) failed += (failed.empty() ? "" : ", ") + script;
  }
  if (failed.empty()) return out.string();
  return "failed: " + failed +
         " (needs Debian's python3-matplotlib and python3-pandas, and the Python module)";
}

}  // namespace

nlohmann::json DemoOptions::ToJson() const {
  return {{"output", output.string()}, {"figures", figures}};
}

nlohmann::json DemoSummary::ToJson() const {
  return {{"calibration",
           {{"path", calibration_file.string()},
            {"report", calibration.ToJson()},
            {"truth",
             {{"fx", truth.depth_camera.fx},
              {"fy", truth.depth_camera.fy},
              {"cx", truth.depth_camera.cx},
              {"cy", truth.depth_camera.cy}}}}},
          {"recording", {{"path", recording.string()}, {"frames", recording_frames}}},
          {"convert", convert.ToJson()},
          {"track", tracking.ToJson()},
          {"evaluate", evaluation.ToJson()},
          {"simulate_track", from_track.ToJson()},
          {"simulate_groundtruth", from_groundtruth.ToJson()},
          {"figures", figures}};
}

std::string DemoSummary::Report() const {
  std::string s;
  char buf[512];
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    s += buf;
  };
  const CalibrateReport& kr = calibration;
  const PinholeCamera& fit = kr.intrinsics.camera;
  line(
      "  calibration  %s: %d views, reprojection RMS %.3f px; fx %.2f (truth %.2f) fy %.2f (%.2f) "
      "cx %.2f (%.2f) cy %.2f (%.2f)\n",
      calibration_file.string().c_str(),
      static_cast<int>(std::count_if(kr.intrinsics.views.begin(), kr.intrinsics.views.end(),
                                     [](const auto& v) { return v.used; })),
      kr.intrinsics.rms_px, fit.fx, truth.depth_camera.fx, fit.fy, truth.depth_camera.fy, fit.cx,
      truth.depth_camera.cx, fit.cy, truth.depth_camera.cy);
  if (kr.stereo && truth.rgb_camera) {
    const PinholeCamera& rc = kr.stereo->rgb.camera;
    const cv::Vec3d t = kr.stereo->rgb_from_depth.Inverse().t, tt = truth.depth_from_rgb.t;
    line(
        "               RGB camera fx %.2f (%.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f); "
        "depth_from_rgb "
        "(%.2f, %.2f, %.2f) mm (%.2f, %.2f, %.2f)\n",
        rc.fx, truth.rgb_camera->fx, rc.fy, truth.rgb_camera->fy, rc.cx, truth.rgb_camera->cx,
        rc.cy, truth.rgb_camera->cy, 1e3 * t[0], 1e3 * t[1], 1e3 * t[2], 1e3 * tt[0], 1e3 * tt[1],
        1e3 * tt[2]);
  }
  if (kr.depth)
    line("               depth model %s, residual RMS %.2f mm against the board planes\n",
         (*kr.depth).value("type", std::string("?")).c_str(),
         1e3 * (*kr.depth).value("rms_m", 0.0));
  line("  recording    %s (%lld frames, groundtruth.csv)\n", recording.string().c_str(),
       static_cast<long long>(recording_frames));
  line("  clouds       %s (%lld frames, organized PCD)\n", clouds.string().c_str(),
       static_cast<long long>(convert.frames_written));
  line("  track        %s (overlay.avi; tracker %.2f ms/frame median)\n", track.string().c_str(),
       tracking.cpu_ms_median);
  const Evaluation& ev = evaluation;
  line(
      "  evaluate     %s: thumb+index error median %.1f mm, p95 %.1f mm, detection %.1f %%, swaps "
      "%lld\n",
      evaluate.string().c_str(), ev.tips_3d_mm.median, ev.tips_3d_mm.p95,
      ev.frames_both_tips_visible
          ? 100.0 * ev.frames_both_tips_detected / ev.frames_both_tips_visible
          : 0.0,
      static_cast<long long>(ev.identity_swaps));
  const haptics::GraspSummary& mt = from_track;
  line(
      "  simulate     %s: grasp %.1f s, cube up %.1f cm and %.1f cm along x, forces up to %.2f N "
      "(thumb) %.2f N (index)\n",
      simulate_track.string().c_str(), mt.grasp_s, 100 * mt.max_lift_m, 100 * mt.displacement_m[0],
      mt.max_force_n[0], mt.max_force_n[1]);
  const haptics::GraspSummary& mg = from_groundtruth;
  line(
      "               (driven by the ground truth: up %.1f cm, %.1f cm along x; carried, the cube "
      "moved %.1f mm in the hand)\n",
      100 * mg.max_lift_m, 100 * mg.displacement_m[0], 1e3 * mg.follow_error_max_m.value_or(NAN));
  line("  figures      %s\n", figures.c_str());
  return s;
}

namespace {

// The staged folder's JSON files name it; once committed they name the final folder.
void RebaseJsonPaths(const fs::path& dir, const std::string& from, const std::string& to) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().extension() != ".json") continue;
    std::string text = ReadFileBytes(e.path());
    bool changed = false;
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to), changed = true;
    if (changed) WriteFileAtomic(e.path(), text);
  }
}

fs::path Rebased(const fs::path& p, const fs::path& from, const fs::path& to) {
  const fs::path rel = p.lexically_relative(from);
  return rel.empty() || *rel.begin() == ".." ? p : to / rel;
}

}  // namespace

DemoSummary RunDemo(const DemoOptions& o) {
  // Every step writes into one staged folder, moved into place when all are done.
  StagedOutputDir out(o.output, o.overwrite);
  DemoOptions staged = o;
  staged.output = out.staging();
  DemoSummary d;
  CalibrateSensor(staged, &d);
  TrackPinch(staged, &d);
  SimulateGrasps(staged, &d);
  d.figures = DrawFigures(staged, d);
  const fs::path final_dir = fs::absolute(o.output);
  for (fs::path* p : {&d.calibration_file, &d.recording, &d.clouds, &d.track, &d.evaluate,
                      &d.simulate_track, &d.simulate_groundtruth})
    *p = Rebased(*p, out.staging(), o.output);
  if (d.figures != "skipped") d.figures = Rebased(d.figures, out.staging(), o.output).string();
  nlohmann::json j = SummaryHeader("demo", o.ToJson());
  j.update(d.ToJson());
  WriteJsonAtomic(out.staging() / "summary.json", j);
  RebaseJsonPaths(out.staging(), fs::absolute(out.staging()).string(), final_dir.string());
  out.Commit();
  return d;
}

}  // namespace depthgrasp
