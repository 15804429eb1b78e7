#include "commands/batch_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "commands/batch_files.h"
#include "commands/batch_manifest.h"
#include "core/error.h"
#include "core/media.h"
#include "core/output.h"
#include "core/plot.h"

namespace fs = std::filesystem;

namespace depthgrasp {

namespace {

// Per recording (x: its row in report.csv), the tips' median error and the
// detection rate; a recording without a value leaves a gap.
cv::Mat3b DrawReport(const std::vector<double>& median_mm, const std::vector<double>& detection) {
  constexpr int kWidth = 900, kPanel = 260;
  cv::Mat3b img(2 * kPanel + 25, kWidth, cv::Vec3b(255, 255, 255));
  std::vector<double> x(median_mm.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  double top = 10;
  for (double v : median_mm)
    if (std::isfinite(v)) top = std::max(top, 10 * std::ceil(v / 10 + 0.1));
  const double x1 = std::max<double>(1, static_cast<double>(x.size()) - 1);
  TracePlot a(img(cv::Rect(0, 0, kWidth, kPanel)), 0, x1, 0, top,
              "thumb+index median 3D error (mm) per recording; gaps: missing or failed", "");
  a.YTicks(top / 5, "%.0f");
  a.Line(x, median_mm, {200, 100, 30}, 2);
  TracePlot b(img(cv::Rect(0, kPanel, kWidth, kPanel + 25)), 0, x1, 0, 100,
              "both tips detected (% of the frames where both are visible)",
              "recording (row of report.csv, from 0)");
  b.YTicks(20, "%.0f");
  b.XTicks(std::min<int>(10, std::max<int>(1, static_cast<int>(x.size()) - 1)), "%.0f");
  b.Line(x, detection, {40, 150, 40}, 2);
  for (size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(median_mm[i]))
      cv::circle(img, {a.X(x[i]), a.Y(median_mm[i])}, 4, {200, 100, 30}, cv::FILLED);
    if (std::isfinite(detection[i]))
      cv::circle(img, {b.X(x[i]), kPanel + b.Y(detection[i])}, 4, {40, 150, 40}, cv::FILLED);
  }
  return img;
}

}  // namespace

int64_t WriteBatchReport(const BatchReportOptions& o) {
  const BatchManifest m = BatchManifest::Read(o.manifest);
  // Failures of every shard.
  std::map<std::pair<std::string, std::string>, std::string> failed;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(m.output, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("failures", 0) != 0 || e.path().extension() != ".csv") continue;
    for (const auto& row : ReadQuotedCsv(e.path()))
      if (row.size() == 3 && row[0] != "recording") failed[{row[0], row[1]}] = row[2];
  }
  auto status = [&](const BatchRecording& r, const std::string& step) -> std::string {
    if (failed.count({r.name, step})) return "failed";
    return fs::exists(m.StepDir(r, step) / "batch.json") ? "done" : "missing";
  };
  auto num = [](const nlohmann::json& j, std::initializer_list<const char*> path) -> std::string {
    const nlohmann::json* p = &j;
    for (const char* k : path) {
      if (!p->is_object() || !p->contains(k)) return "";
      p = &(*p)[k];
    }
    if (!p->is_number()) return "";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", p->get<double>());
    return buf;
  };
  std::string header = "recording";
  for (const auto& s : m.steps) header += "," + s;
  header +=
      ",frames,tracked_share,tracker_cpu_ms_median,tips_median_mm,tips_p95_mm,detection_rate,"
      "identity_swaps,max_force_thumb_n,max_force_index_n,max_lift_m";
  const bool captures = std::any_of(m.recordings.begin(), m.recordings.end(),
                                    [](const BatchRecording& r) { return r.capture; });
  if (captures) header += ",calibrate,reprojection_rms_px,depth_rms_mm";
  std::string csv = header + "\n";
  std::vector<std::string> labels;
  std::vector<double> medians, detection;
  for (const auto& r : m.recordings) {
    std::string row = Csv(r.name);
    if (r.capture) {  // a capture set: only its calibration's columns
      row += std::string(m.steps.size() + 10, ',');
      const std::string st = status(r, "calibrate");
      nlohmann::json rep;
      if (st == "done") rep = ReadJsonOr(m.StepDir(r, "calibrate") / "calibration_report.json");
      const std::string depth = num(rep, {"report", "depth_model", "rms_m"});
      row += "," + st + "," + num(rep, {"report", "intrinsics", "rms_px"}) + "," +
             (depth.empty() ? "" : std::to_string(1000 * std::stod(depth)));
      csv += row + "\n";
      continue;
    }
    for (const auto& s : m.steps) row += "," + status(r, s);
    nlohmann::json track, eval, sim;
    if (status(r, "track") == "done") track = ReadJsonOr(m.StepDir(r, "track") / "summary.json");
    if (status(r, "evaluate") == "done")
      eval = ReadJsonOr(m.StepDir(r, "evaluate") / "evaluation.json");
    if (status(r, "simulate") == "done")
      sim = ReadJsonOr(m.StepDir(r, "simulate") / "summary.json");
    std::string tracked_share;
    if (track.is_object()) {
      const auto& s = track["summary"];
      const double frames = s.value("frames", 0.0);
      const double tracked =
          s.contains("status_counts") ? s["status_counts"].value("tracked", 0.0) : 0.0;
      if (frames > 0) tracked_share = std::to_string(tracked / frames);
    }
    std::string detection_rate;
    if (eval.is_object()) {
      const auto& e = eval["evaluation"];
      const double v = e.value("frames_both_tips_visible", 0.0);
      if (v > 0) detection_rate = std::to_string(e.value("frames_both_tips_detected", 0.0) / v);
    }
    row += "," + num(track, {"summary", "frames"}) + "," + tracked_share + "," +
           num(track, {"summary", "cpu_ms_median"}) + "," +
           num(eval, {"evaluation", "tips_error_3d_mm", "median"}) + "," +
           num(eval, {"evaluation", "tips_error_3d_mm", "p95"}) + "," + detection_rate + "," +
           num(eval, {"evaluation", "identity_swaps"}) + "," +
           num(sim, {"summary", "max_force_thumb_n"}) + "," +
           num(sim, {"summary", "max_force_index_n"}) + "," + num(sim, {"summary", "max_lift_m"});
    if (captures) row += ",,,";
    csv += row + "\n";
    const std::string med = num(eval, {"evaluation", "tips_error_3d_mm", "median"});
    labels.push_back(r.name);
    medians.push_back(med.empty() ? std::nan("") : std::stod(med));
    detection.push_back(detection_rate.empty() ? std::nan("") : 100 * std::stod(detection_rate));
  }
  StagedOutputDir out(m.output / "report", true);
  WriteFileAtomic(out.staging() / "report.csv", csv);
  if (std::find(m.steps.begin(), m.steps.end(), "evaluate") != m.steps.end()) {
    if (!media::WriteImage(out.staging() / "report.png", DrawReport(medians, detection)))
      throw IoError((m.output / "report" / "report.png").string() + ": cannot write PNG");
  }
  nlohmann::json j = SummaryHeader("batch report", {{"manifest", m.file.string()}});
  j["recordings"] = labels;
  j["steps"] = m.steps;
  WriteJsonAtomic(out.staging() / "summary.json", j);
  out.Commit();
  return static_cast<int64_t>(m.recordings.size());
}

}  // namespace depthgrasp
