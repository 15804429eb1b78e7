#include "tracking/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/frame.h"
#include "core/plot.h"
#include "core/stats.h"
#include "tracking/observation.h"
#include "tracking/session.h"

namespace depthgrasp {

ErrorStats ErrorStats::Of(std::vector<double> v) {
  ErrorStats s;
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  s.count = static_cast<int64_t>(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  const std::vector<double> q = Percentiles(v, {0.5, 0.95, 1.0});
  s.median = q[0];
  s.p95 = q[1];
  s.max = q[2];
  return s;
}

nlohmann::json ErrorStats::ToJson() const {
  return {{"count", count}, {"mean", mean}, {"median", median}, {"p95", p95}, {"max", max}};
}

namespace {

// Frame-to-frame acceleration magnitudes (mm per frame^2), at frames `at`
// allows (all by default).
ErrorStats JitterMm(const std::vector<std::optional<cv::Vec3d>>& p,
                    const std::vector<bool>& at = {}) {
  std::vector<double> a;
  for (size_t i = 1; i + 1 < p.size(); ++i)
    if (p[i - 1] && p[i] && p[i + 1] && (at.empty() || at[i]))
      a.push_back(cv::norm(*p[i + 1] - 2 * *p[i] + *p[i - 1]) * 1e3);
  return ErrorStats::Of(a);
}

// Frames where the true point is at rest: it moves less than 1 cm/s between
// the frames either side (t_s is the track's clock).
std::vector<bool> AtRest(const std::vector<std::optional<cv::Vec3d>>& truth,
                         const std::vector<double>& t_s) {
  std::vector<bool> rest(truth.size(), false);
  for (size_t i = 1; i + 1 < truth.size(); ++i)
    if (truth[i - 1] && truth[i + 1] && t_s[i + 1] > t_s[i - 1])
      rest[i] = cv::norm(*truth[i + 1] - *truth[i - 1]) / (t_s[i + 1] - t_s[i - 1]) < 0.01;
  return rest;
}

// The shift k (frames) for which filtered[t] best matches truth[t - k].
int LagFrames(const std::vector<std::optional<cv::Vec3d>>& filt,
              const std::vector<std::optional<cv::Vec3d>>& truth) {
  int lag = 0;
  double best = 1e300;
  for (int k = -3; k <= 5; ++k) {
    double sum = 0;
    int n = 0;
    for (size_t t = 0; t < filt.size(); ++t) {
      const long s = static_cast<long>(t) - k;
      if (s < 0 || s >= static_cast<long>(truth.size()) || !filt[t] ||
          !truth[static_cast<size_t>(s)])
        continue;
      sum += cv::norm(*filt[t] - *truth[static_cast<size_t>(s)]);
      ++n;
    }
    if (n > 10 && sum / n < best) best = sum / n, lag = k;
  }
  return lag;
}

// A tip this far from its own finger's truth, and nearer another's, is on the wrong finger.
constexpr double kWrongFingerM = 0.015;

// Detection and identity over the frames where both tips are visible, also
// by the tips' true distance in 25 cm bins.
void ScoreDetection(const CsvTable& track, const CsvTable& gt, Evaluation* ev) {
  constexpr double kDetectionBinM = 0.25;
  const DistanceBins detection_bins(kDetectionBinM);
  std::map<int, std::pair<int64_t, int64_t>> detected_by_z;  // bin: visible, detected
  for (size_t r = 0; r < track.rows(); ++r) {
    const auto gt_t = gt.Point3(r, "thumb_tip"), gt_i = gt.Point3(r, "index_tip");
    if (!gt_t || !gt_i) continue;
    if (gt.Number(r, gt.Column("thumb_tip_visible")) != 1.0 ||
        gt.Number(r, gt.Column("index_tip_visible")) != 1.0)
      continue;
    ++ev->frames_both_tips_visible;
    auto& bin = detected_by_z[detection_bins.Index(0.5 * ((*gt_t)[2] + (*gt_i)[2]))];
    ++bin.first;
    const auto t = track.Point3(r, "raw_thumb_tip"), i = track.Point3(r, "raw_index_tip");
    if (!t || !i || TrackCsvStatus(track, r) != TrackStatus::kTracked) continue;
    ++ev->frames_both_tips_detected;
    ++bin.second;
    const double keep = cv::norm(*t - *gt_t) + cv::norm(*i - *gt_i),
                 swap = cv::norm(*t - *gt_i) + cv::norm(*i - *gt_t);
    if (swap < keep) ++ev->identity_swaps;
    // Thumb or index on another finger: nearer another fingertip's truth than
    // its own (of those the truth has), and by more than a finger's width.
    bool wrong = false;
    for (const auto& [name, p] : {std::pair{"thumb_tip", *t}, std::pair{"index_tip", *i}}) {
      const double own = cv::norm(p - *gt.Point3(r, name));
      for (const char* other : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"})
        if (std::string(other) != name)
          if (const auto q = gt.Point3(r, other))
            wrong |= cv::norm(p - *q) < own && own > kWrongFingerM;
    }
    ev->wrong_finger += wrong;
  }
  for (const auto& [b, n] : detected_by_z)
    ev->detection_by_distance.push_back(
        {b * kDetectionBinM, (b + 1) * kDetectionBinM, n.first, n.second});
}

// "worse" when the filter's 95 % interval lies above zero, "better" when
// below, else "indistinguishable"; "unscored" without frames to compare.
const char* Verdict(const QuantileDifference& d) {
  if (std::isnan(d.value)) return "unscored";
  return d.low > 0 ? "worse" : d.high < 0 ? "better" : "indistinguishable";
}

nlohmann::json EffectJson(const QuantileDifference& d) {
  return {{"difference", d.value}, {"ci95", {d.low, d.high}}, {"verdict", Verdict(d)}};
}

}  // namespace

Evaluation EvaluateTrack(const CsvTable& track, const CsvTable& gt, const PinholeCamera& cam,
                         std::vector<ErrorRow>* rows) {
  if (track.rows() != gt.rows())
    throw DataError({track.path()}, std::to_string(track.rows()) +
                                        " frames, but the ground truth " + gt.path() + " has " +
                                        std::to_string(gt.rows()));
  const int tf = track.Column("frame"), gf = gt.Column("frame");
  for (size_t r = 0; r < track.rows(); ++r) {
    const double frame = track.Number(r, tf);
    if (!(frame >= 0 && frame < 9e15) || frame != std::floor(frame))
      throw DataError({track.path()}, "line " + std::to_string(r + 2) + ": frame '" +
                                          track.Text(r, tf) + "': expected a whole number >= 0");
    if (frame != gt.Number(r, gf))
      throw DataError({track.path()}, "line " + std::to_string(r + 2) + ": frame " +
                                          track.Text(r, tf) + " where the ground truth has frame " +
                                          gt.Text(r, gf));
  }
  Evaluation ev;
  ev.frames = static_cast<int64_t>(track.rows());
  const std::vector<std::string>& names = HandPointNames();
  std::vector<double> tips_err;
  std::vector<std::pair<double, double>> tips_by_z;
  std::vector<double> t_s(track.rows());
  const int t_col = track.Has("t_s") ? track.Column("t_s") : -1;
  for (size_t r = 0; r < track.rows(); ++r)
    t_s[r] = t_col >= 0 ? track.Number(r, t_col) : static_cast<double>(r) / kKinectFps;
  for (const auto& name : names) {
    if (!track.Has(name + "_x") || !gt.Has(name + "_x")) continue;
    PointEvaluation pe;
    std::vector<double> e3, e2, raw3, measured3;
    std::vector<std::optional<cv::Vec3d>> filt, raw, truth;
    const int vis_col = gt.Column(name + "_visible");
    for (size_t r = 0; r < track.rows(); ++r) {
      const auto g = gt.Point3(r, name);
      const auto f = track.Point3(r, name);
      const auto w = track.Point3(r, "raw_" + name);
      const bool visible = gt.Number(r, vis_col) == 1.0;
      filt.push_back(f);
      raw.push_back(w);
      truth.push_back(g);
      if (!g || !visible) continue;
      ++pe.frames_visible;
      // A hand with its fingers closed (`palm`) has its palm measured.
      const TrackStatus status = TrackCsvStatus(track, r);
      const bool measured =
          w.has_value() && (status == TrackStatus::kTracked ||
                            (status == TrackStatus::kPalm && name == "palm_center"));
      if (measured) ++pe.frames_detected;
      if (!f) continue;
      const double err = cv::norm(*f - *g) * 1e3;
      const cv::Point2d pf = cam.Project({(*f)[0], (*f)[1], (*f)[2]}),
                        pg = cam.Project({(*g)[0], (*g)[1], (*g)[2]});
      const double err2 = cv::norm(pf - pg);
      e3.push_back(err);
      e2.push_back(err2);
      const double raw_err = w ? cv::norm(*w - *g) * 1e3 : NAN;
      if (w) raw3.push_back(raw_err), measured3.push_back(err);
      if (name == "thumb_tip" || name == "index_tip") {
        tips_err.push_back(err);
        tips_by_z.emplace_back((*g)[2], err);
      }
      if (rows)
        rows->push_back(
            {static_cast<int64_t>(track.Number(r, tf)), name, (*g)[2], err, err2, raw_err});
    }
    pe.error_3d_mm = ErrorStats::Of(e3);
    pe.error_2d_px = ErrorStats::Of(e2);
    pe.raw_error_3d_mm = ErrorStats::Of(raw3);
    pe.measured_frames_error_3d_mm = ErrorStats::Of(measured3);
    const std::vector<QuantileDifference> effect = PairedQuantileDifferences(
        measured3, raw3, {0.5, 0.95}, kFilterEffectBlockFrames, kFilterEffectResamples);
    pe.filter_effect_median_mm = effect[0];
    pe.filter_effect_p95_mm = effect[1];
    const ErrorStats jr = JitterMm(raw), jf = JitterMm(filt);
    pe.jitter_raw_mm = jr.median;
    pe.jitter_filtered_mm = jf.median;
    pe.jitter_raw_mean_mm = jr.mean;
    pe.jitter_filtered_mean_mm = jf.mean;
    const std::vector<bool> rest = AtRest(truth, t_s);
    const ErrorStats rr = JitterMm(raw, rest), rf = JitterMm(filt, rest);
    pe.rest_frames = rr.count;
    pe.jitter_rest_raw_mm = rr.median;
    pe.jitter_rest_filtered_mm = rf.median;
    pe.lag_frames = LagFrames(filt, truth);
    ev.points[name] = pe;
  }
  ev.tips_3d_mm = ErrorStats::Of(tips_err);
  ScoreDetection(track, gt, &ev);
  // Error against distance, 10 cm bins.
  const DistanceBins by_z(0.1);
  std::map<int, std::vector<double>> bins;
  for (const auto& [z, e] : tips_by_z) bins[by_z.Index(z)].push_back(e);
  for (auto& [b, v] : bins)
    ev.tips_error_by_distance.emplace_back(by_z.Centre(b), ErrorStats::Of(v));
  return ev;
}

nlohmann::json Evaluation::ToJson() const {
  nlohmann::json pts = nlohmann::json::object();
  for (const auto& [name, p] : points)
    pts[name] = {
        {"error_3d_mm", p.error_3d_mm.ToJson()},
        {"raw_error_3d_mm", p.raw_error_3d_mm.ToJson()},
        {"measured_frames_error_3d_mm", p.measured_frames_error_3d_mm.ToJson()},
        {"filter_effect",
         {{"median_mm", EffectJson(p.filter_effect_median_mm)},
          {"p95_mm", EffectJson(p.filter_effect_p95_mm)},
          {"block_frames", kFilterEffectBlockFrames},
          {"resamples", kFilterEffectResamples}}},
        {"error_2d_px", p.error_2d_px.ToJson()},
        {"frames_visible", p.frames_visible},
        {"frames_detected", p.frames_detected},
        {"detection_rate",
         p.frames_visible ? static_cast<double>(p.frames_detected) / p.frames_visible : 0.0},
        {"jitter_raw_median_mm", p.jitter_raw_mm},
        {"jitter_filtered_median_mm", p.jitter_filtered_mm},
        {"jitter_raw_mean_mm", p.jitter_raw_mean_mm},
        {"jitter_filtered_mean_mm", p.jitter_filtered_mean_mm},
        {"jitter_at_rest",
         {{"frames", p.rest_frames},
          {"raw_median_mm", p.jitter_rest_raw_mm},
          {"filtered_median_mm", p.jitter_rest_filtered_mm}}},
        {"lag_frames", p.lag_frames}};
  nlohmann::json by_z = nlohmann::json::array();
  for (const auto& [z, s] : tips_error_by_distance)
    by_z.push_back({{"z_m", z}, {"error_3d_mm", s.ToJson()}});
  nlohmann::json detection = nlohmann::json::array();
  for (const DetectionBin& d : detection_by_distance)
    detection.push_back({{"from_m", d.from_m},
                         {"to_m", d.to_m},
                         {"frames_both_tips_visible", d.visible},
                         {"frames_both_tips_detected", d.detected},
                         {"detection_rate", static_cast<double>(d.detected) / d.visible}});
  return {
      {"frames", frames},
      {"tips_error_3d_mm", tips_3d_mm.ToJson()},
      {"frames_both_tips_visible", frames_both_tips_visible},
      {"frames_both_tips_detected", frames_both_tips_detected},
      {"detection_rate", frames_both_tips_visible ? static_cast<double>(frames_both_tips_detected) /
                                                        frames_both_tips_visible
                                                  : 0.0},
      {"identity_swaps", identity_swaps},
      {"wrong_finger", wrong_finger},
      {"wrong_finger_rate", frames_both_tips_detected
                                ? static_cast<double>(wrong_finger) / frames_both_tips_detected
                                : 0.0},
      {"identity_swap_rate", frames_both_tips_detected
                                 ? static_cast<double>(identity_swaps) / frames_both_tips_detected
                                 : 0.0},
      {"points", pts},
      {"tips_error_by_distance", by_z},
      {"detection_by_distance", detection}};
}

std::string Evaluation::BriefReport() const {
  // Nothing to score (labels of frames without a hand): no errors to report.
  if (frames_both_tips_visible == 0 && tips_3d_mm.count == 0)
    return "evaluate: no frame shows both thumb and index tips, so no tip errors";
  char buf[400];
  const auto t = points.count("thumb_tip") ? points.at("thumb_tip") : PointEvaluation();
  const auto i = points.count("index_tip") ? points.at("index_tip") : PointEvaluation();
  std::snprintf(
      buf, sizeof buf,
      "evaluate: thumb+index 3D error median %.1f mm, p95 %.1f mm; detection %.1f %% of %lld "
      "frames with both "
      "tips visible; identity swaps %lld, on a wrong finger %lld; median jitter raw/filtered thumb "
      "%.2f/%.2f mm, index "
      "%.2f/%.2f mm; lag %d/%d frames",
      tips_3d_mm.median, tips_3d_mm.p95,
      frames_both_tips_visible ? 100.0 * frames_both_tips_detected / frames_both_tips_visible : 0.0,
      static_cast<long long>(frames_both_tips_visible), static_cast<long long>(identity_swaps),
      static_cast<long long>(wrong_finger), t.jitter_raw_mm, t.jitter_filtered_mm, i.jitter_raw_mm,
      i.jitter_filtered_mm, t.lag_frames, i.lag_frames);
  // Where the filter is worse than its measurements beyond their scatter.
  std::string worse;
  for (const auto& [name, p] : points)
    for (const auto& [stat, d] :
         {std::pair{"median", p.filter_effect_median_mm}, std::pair{"p95", p.filter_effect_p95_mm}})
      if (Verdict(d) == std::string("worse")) {
        char item[120];
        std::snprintf(item, sizeof item, "%s%s %s +%.2f mm", worse.empty() ? "" : ", ",
                      name.c_str(), stat, d.value);
        worse += item;
      }
  return std::string(buf) +
         "; filter worse than its measurements (95 %): " + (worse.empty() ? "nowhere" : worse);
}

cv::Mat3b DrawErrorTraces(const std::vector<ErrorRow>& rows, int64_t frames) {
  std::vector<std::string> names;  // in the order the rows give them
  for (const ErrorRow& r : rows)
    if (std::find(names.begin(), names.end(), r.point) == names.end()) names.push_back(r.point);
  constexpr int kWidth = 900, kPanel = 130;
  constexpr double kTopMm = 50;  // errors above are drawn at the top edge
  cv::Mat3b img(std::max<int>(1, static_cast<int>(names.size())) * kPanel + 25, kWidth,
                cv::Vec3b(255, 255, 255));
  for (size_t k = 0; k < names.size(); ++k) {
    const size_t n = static_cast<size_t>(frames);
    std::vector<double> x(n), y(n, NAN), y_raw(n, NAN);
    std::vector<double> errs, raw_errs;
    for (int64_t f = 0; f < frames; ++f) x[static_cast<size_t>(f)] = static_cast<double>(f);
    for (const ErrorRow& r : rows)
      if (r.point == names[k] && r.frame >= 0 && r.frame < frames) {
        y[static_cast<size_t>(r.frame)] = r.error_3d_mm;
        y_raw[static_cast<size_t>(r.frame)] = r.raw_error_3d_mm;
        errs.push_back(r.error_3d_mm);
        raw_errs.push_back(r.raw_error_3d_mm);
      }
    const ErrorStats s = ErrorStats::Of(errs), raw = ErrorStats::Of(raw_errs);
    char title[200];
    std::snprintf(
        title, sizeof title,
        "%s, %lld frame%s: 3D error filtered (blue) median %.1f mm, p95 %.1f; measured (grey) "
        "%.1f, %.1f",
        names[k].c_str(), static_cast<long long>(s.count), s.count == 1 ? "" : "s", s.median, s.p95,
        raw.median, raw.p95);
    const bool last = k + 1 == names.size();
    TracePlot plot(img(cv::Rect(0, static_cast<int>(k) * kPanel, kWidth, kPanel + (last ? 25 : 0))),
                   0, static_cast<double>(std::max<int64_t>(1, frames - 1)), 0, kTopMm, title,
                   last ? "frame" : "");
    plot.YTicks(25, "%.0f mm");
    if (last) plot.XTicksRound(6, "%.0f");
    plot.Line(x, y_raw, {170, 170, 170}, 1);
    plot.Line(x, y, {200, 100, 30}, 1);
  }
  if (names.empty())
    cv::putText(img, "no point scored: the track reports no point where the truth shows one",
                {20, 80}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {60, 60, 60}, 1, cv::LINE_AA);
  return img;
}

}  // namespace depthgrasp
