#include "apps/gestures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/plot.h"
#include "core/stats.h"
#include "tracking/session.h"

namespace depthgrasp {
namespace {

// Trajectory resampled to n points evenly in time (linear interpolation).
std::vector<cv::Vec3d> ResampleInTime(const std::vector<double>& t, const std::vector<cv::Vec3d>& p,
                                      int n) {
  std::vector<cv::Vec3d> out;
  out.reserve(static_cast<size_t>(n));
  size_t j = 0;
  for (int k = 0; k < n; ++k) {
    const double tk = t.front() + (t.back() - t.front()) * k / (n - 1);
    while (j + 2 < t.size() && t[j + 1] < tk) ++j;
    const double span = t[j + 1] - t[j];
    const double a = span > 0 ? std::clamp((tk - t[j]) / span, 0.0, 1.0) : 0.0;
    out.push_back(p[j] + (p[j + 1] - p[j]) * a);
  }
  return out;
}

double Extent(const std::vector<cv::Vec3d>& p) {
  cv::Vec3d lo = p.front(), hi = p.front();
  for (const cv::Vec3d& q : p)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], q[k]), hi[k] = std::max(hi[k], q[k]);
  return std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
}

// Templates in normalised units (start at the origin, extent 1).
std::vector<std::pair<std::string, std::vector<cv::Vec3d>>> MakeTemplates(int n) {
  std::vector<std::pair<std::string, std::vector<cv::Vec3d>>> out;
  auto add = [&](const std::string& name, auto f) {
    std::vector<cv::Vec3d> v;
    for (int k = 0; k < n; ++k) v.push_back(f(static_cast<double>(k) / (n - 1)));
    out.push_back({name, v});
  };
  auto bump = [](double s) { return 0.5 * (1 - std::cos(2 * M_PI * s)); };
  add("forward", [&](double s) { return cv::Vec3d(0, 0, -bump(s)); });
  add("backward", [&](double s) { return cv::Vec3d(0, 0, bump(s)); });
  // Circles from eight starting points; clockwise for the user facing the
  // sensor is top -> image left -> bottom -> image right (x right, y down).
  for (int phase = 0; phase < 8; ++phase)
    for (double sign : {-1.0, 1.0}) {
      const double a0 = phase * M_PI / 4;
      auto on = [&](double a) { return 0.5 * cv::Vec3d(sign * std::sin(a), -std::cos(a), 0); };
      add(sign < 0 ? "rotate_cw" : "rotate_ccw",
          [&](double s) { return on(a0 + 2 * M_PI * s) - on(a0); });
    }
  return out;
}

}  // namespace

GestureInput GestureInputFrom(const TrackFrame& f) {
  GestureInput in{f.frame, f.device_ts, f.t_s, std::nullopt, 0};
  // A hand with its fingers closed (`palm`) still moves its palm: measured,
  // with no fingertips.
  const bool measured = PalmMeasured(f.status);
  if (const auto it = f.points.find("palm_center");
      it != f.points.end() && (measured || f.status == TrackStatus::kCoasting)) {
    in.palm_m = it->second.raw_m ? it->second.raw_m : it->second.FilteredPosition();
    in.measured = measured && it->second.raw_m.has_value();
  }
  for (const char* tip : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"})
    if (const auto it = f.points.find(tip); it != f.points.end() && it->second.raw_m) ++in.tips;
  return in;
}

GestureInput GestureInputFrom(const CsvTable& t, size_t r) {
  GestureInput in{t.Integer(r, t.Column("frame"), 0, kMaxFrame),
                  static_cast<uint32_t>(t.Integer(r, t.Column("device_ts"), 0, UINT32_MAX)),
                  t.Finite(r, t.Column("t_s")), std::nullopt, 0};
  const TrackStatus status = TrackCsvStatus(t, r);
  const bool measured = PalmMeasured(status);
  if (measured || status == TrackStatus::kCoasting) {
    in.palm_m = t.Has("raw_palm_center_x") ? t.Point3(r, "raw_palm_center") : std::nullopt;
    in.measured = measured && (in.palm_m || !t.Has("raw_palm_center_x"));
    if (!in.palm_m) in.palm_m = t.Point3(r, "palm_center");
  }
  for (const char* tip : {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"})
    if (t.Has(std::string("raw_") + tip + "_x") && t.Point3(r, std::string("raw_") + tip))
      ++in.tips;
  return in;
}

const std::vector<std::string>& GestureCommands() {
  static const std::vector<std::string> c = {"forward", "backward", "rotate_cw", "rotate_ccw",
                                             "stop"};
  return c;
}

bool GestureOptions::Check(std::string* error) const {
  OptionCheck c("gestures", error);
  c.Gt("start_speed_m_s", start_speed_m_s, 0.0)
      .That(rest_speed_m_s > 0 && rest_speed_m_s < start_speed_m_s, "rest_speed_m_s",
            rest_speed_m_s, "must be in (0, start_speed_m_s)")
      .Ge("rest_s", rest_s, 0.0)
      .Gt("speed_window_s", speed_window_s, 0.0)
      .Gt("min_duration_s", min_duration_s, 0.0)
      .That(max_duration_s > min_duration_s, "max_duration_s", max_duration_s,
            "must be > min_duration_s")
      .Gt("min_extent_m", min_extent_m, 0.0)
      .Gt("max_closure", max_closure, 0.0)
      .Ge("samples", samples, 4)
      .Ge("band", band, 0.0)
      .Gt("accept", accept, 0.0)
      .Ge("margin", margin, 1.0)
      .Gt("stop_hold_s", stop_hold_s, 0.0)
      .That(stop_still_speed_m_s > 0 && stop_still_speed_m_s <= rest_speed_m_s,
            "stop_still_speed_m_s", stop_still_speed_m_s, "must be in (0, rest_speed_m_s]")
      .Gt("stop_box_m", stop_box_m, 0.0)
      .Gt("stop_drift_m", stop_drift_m, 0.0)
      .Ge("stop_min_tips", stop_min_tips, 0)
      .That(stop_open_share >= 0 && stop_open_share <= 1, "stop_open_share", stop_open_share,
            "must be in [0, 1]")
      .Gt("max_gap_s", max_gap_s, 0.0)
      .Ge("turn_s", turn_s, 0.0);
  return c.ok();
}

nlohmann::json GestureOptions::ToJson() const {
  return {{"start_speed_m_s", start_speed_m_s},
          {"rest_speed_m_s", rest_speed_m_s},
          {"rest_s", rest_s},
          {"speed_window_s", speed_window_s},
          {"duration_s", {min_duration_s, max_duration_s}},
          {"min_extent_m", min_extent_m},
          {"max_closure", max_closure},
          {"samples", samples},
          {"band", band},
          {"accept", accept},
          {"margin", margin},
          {"stop_hold_s", stop_hold_s},
          {"stop_still_speed_m_s", stop_still_speed_m_s},
          {"stop_box_m", stop_box_m},
          {"stop_drift_m", stop_drift_m},
          {"stop_min_tips", stop_min_tips},
          {"stop_open_share", stop_open_share},
          {"max_gap_s", max_gap_s},
          {"turn_s", turn_s},
          {"method",
           "motions segmented at rests, matched by DTW against push, pull and circle templates "
           "(normalised for position and size); stop: an open hand held still"}};
}

double DtwDistance(const std::vector<cv::Vec3d>& a, const std::vector<cv::Vec3d>& b, int band) {
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  const double inf = std::numeric_limits<double>::infinity();
  // cost[i][j] and the number of steps of its path, for the path-length mean.
  std::vector<double> cost(static_cast<size_t>((n + 1) * (m + 1)), inf);
  std::vector<int> steps(cost.size(), 0);
  auto at = [&](int i, int j) { return static_cast<size_t>(i * (m + 1) + j); };
  cost[at(0, 0)] = 0;
  const int w = std::max(band, std::abs(n - m));
  for (int i = 1; i <= n; ++i)
    for (int j = std::max(1, i - w); j <= std::min(m, i + w); ++j) {
      const double d = cv::norm(a[static_cast<size_t>(i - 1)] - b[static_cast<size_t>(j - 1)]);
      size_t best = at(i - 1, j - 1);
      if (cost[at(i - 1, j)] < cost[best]) best = at(i - 1, j);
      if (cost[at(i, j - 1)] < cost[best]) best = at(i, j - 1);
      cost[at(i, j)] = cost[best] + d;
      steps[at(i, j)] = steps[best] + 1;
    }
  return cost[at(n, m)] / std::max(1, steps[at(n, m)]);
}

GestureRecognizer::GestureRecognizer(const GestureOptions& options)
    : options_(options), templates_(MakeTemplates(options.samples)) {
  std::string why;
  if (!options_.Check(&why)) throw UsageError(why);
}

GestureMatch GestureRecognizer::Classify(const std::vector<double>& t,
                                         const std::vector<cv::Vec3d>& p) const {
  GestureMatch m;
  if (p.size() < 3) return m.reason = "too few samples", m;
  const double duration = t.back() - t.front();
  if (duration < options_.min_duration_s) return m.reason = "too short", m;
  if (duration > options_.max_duration_s) return m.reason = "too long", m;
  const double extent = Extent(p);
  if (extent < options_.min_extent_m) return m.reason = "too small", m;
  if (cv::norm(p.back() - p.front()) > options_.max_closure * extent)
    return m.reason = "does not return", m;
  std::vector<cv::Vec3d> q = ResampleInTime(t, p, options_.samples);
  const cv::Vec3d origin = q.front();
  for (cv::Vec3d& v : q) v = (v - origin) / extent;
  const int band = static_cast<int>(std::lround(options_.band * options_.samples));
  std::map<std::string, double> best;
  for (const auto& [name, tmpl] : templates_) {
    const double d = DtwDistance(q, tmpl, band);
    if (!best.count(name) || d < best[name]) best[name] = d;
  }
  m.distance = m.runner_up = std::numeric_limits<double>::infinity();
  std::string winner;
  for (const auto& [name, d] : best) {
    if (d < m.distance) {
      m.runner_up = m.distance;
      m.distance = d;
      winner = name;
    } else if (d < m.runner_up) {
      m.runner_up = d;
    }
  }
  if (m.distance > options_.accept) return m.reason = "matches no template", m;
  if (m.distance * options_.margin > m.runner_up) return m.reason = "ambiguous", m;
  m.command = winner;
  return m;
}

std::optional<GestureEvent> GestureRecognizer::Add(const GestureInput& in) {
  if (!in.palm_m) {
    if (in.t_s - last_seen_ > options_.max_gap_s) {
      if (moving_) ++rejections_["palm lost"], ++motions_;
      moving_ = false;
      history_.clear();
      stop_armed_ = true;
      rest_since_ = -1;
      still_since_ = -1e9;
    }
    return std::nullopt;
  }
  last_seen_ = in.t_s;
  // Per axis the median of the last three palm positions: the palm centre's
  // single-frame jumps do not break a rest or bend a trajectory.
  cv::Vec3d p = *in.palm_m;
  if (history_.size() >= 2 && in.t_s - history_[history_.size() - 2].t < 3.5 / 30.0) {
    const cv::Vec3d& a = history_[history_.size() - 2].raw;
    const cv::Vec3d& b = history_.back().raw;
    for (int k = 0; k < 3; ++k)
      p[k] = std::max(std::min(a[k], b[k]), std::min(std::max(a[k], b[k]), p[k]));
  }
  history_.push_back({in.t_s, p, in.tips, in.measured, *in.palm_m});
  // Speed over the window.
  size_t k = history_.size() - 1;
  constexpr double kEps = 1e-6;  // frame times are sums of steps: compare with slack
  while (k > 0 && in.t_s - history_[k].t < options_.speed_window_s - kEps) --k;
  const double dt = in.t_s - history_[k].t;
  const double speed = dt > 0 ? cv::norm(p - history_[k].p) / dt : 0.0;
  history_.back().speed = speed;
  std::optional<GestureEvent> event;
  if (!moving_) {
    if (speed > options_.start_speed_m_s) {
      moving_ = true;
      rest_since_ = -1;
      size_t s = history_.size() - 1;
      while (s > 0 && in.t_s - history_[s].t < options_.speed_window_s + 0.3) {
        const size_t b = s;
        size_t a = b;
        while (a > 0 && history_[b].t - history_[a].t < options_.speed_window_s - kEps) --a;
        const double span = history_[b].t - history_[a].t;
        if (span > 0 && cv::norm(history_[b].p - history_[a].p) / span < options_.rest_speed_m_s)
          break;
        --s;
      }
      // The motion began where the palm last rested. After a pause too short to
      // be sure it was a rest (it may be a push's turn), the motion before it may
      // go on: both readings are judged when the motion ends.
      motion_start_ = s;
      merge_ = pending_ && history_[s].t - pending_rest_ <= options_.turn_s;
      merge_start_ = pending_start_;
      pending_ = false;
    } else {
      event = CheckStop(in, speed);
    }
  } else if (speed < options_.rest_speed_m_s) {
    if (rest_since_ < 0) rest_since_ = in.t_s;
    if (in.t_s - rest_since_ >= options_.rest_s - kEps) event = EndMotion(in);
  } else {
    rest_since_ = -1;
  }
  if (pending_ && in.t_s - pending_rest_ > options_.turn_s + options_.speed_window_s + 0.3)
    pending_ = false;
  // Keep what a motion or a stop can still need.
  const double keep = std::max(options_.max_duration_s, options_.stop_hold_s) + 1.0;
  size_t needed = moving_ ? motion_start_ : history_.size();
  if (pending_) needed = std::min(needed, pending_start_);
  if (moving_ && merge_) needed = std::min(needed, merge_start_);
  size_t drop = 0;
  while (drop < needed && in.t_s - history_[drop].t > keep) ++drop;
  if (drop > 0) {
    history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(drop));
    motion_start_ -= std::min(motion_start_, drop);
    pending_start_ -= std::min(pending_start_, drop);
    merge_start_ -= std::min(merge_start_, drop);
  }
  if (event) events_.push_back(*event);
  return event;
}

std::optional<GestureEvent> GestureRecognizer::EndMotion(const GestureInput& in) {
  moving_ = false;
  ++motions_;
  auto samples = [&](size_t from, std::vector<double>* t, std::vector<cv::Vec3d>* p) {
    for (size_t k = from; k < history_.size() && history_[k].t <= rest_since_ + 1e-9; ++k) {
      t->push_back(history_[k].t);
      p->push_back(history_[k].p);
    }
  };
  std::vector<double> t;
  std::vector<cv::Vec3d> p;
  samples(motion_start_, &t, &p);
  if (p.size() >= 2 && Extent(p) >= options_.min_extent_m) {
    stop_armed_ = true;  // after a real motion, a stop needs a new hold
    still_since_ = rest_since_;
  }
  GestureMatch m = Classify(t, p);
  size_t start = motion_start_;
  if (m.command.empty() && merge_) {  // this motion and the one before it, as one
    std::vector<double> tm;
    std::vector<cv::Vec3d> pm;
    samples(merge_start_, &tm, &pm);
    const GestureMatch merged = Classify(tm, pm);
    if (!merged.command.empty() || m.reason != "does not return") m = merged, start = merge_start_;
  }
  merge_ = false;
  {
    std::vector<cv::Vec3d> judged;
    for (size_t k = start; k < history_.size() && history_[k].t <= rest_since_ + 1e-9; ++k)
      judged.push_back(history_[k].p);
    log_.push_back({history_[start].t, rest_since_, judged.size() >= 2 ? Extent(judged) : 0.0, m});
  }
  // Half a push or a pull: it may go on after a short turn.
  pending_ = m.reason == "does not return";
  pending_start_ = start;
  pending_rest_ = rest_since_;
  rest_since_ = -1;
  if (m.command.empty()) {
    ++rejections_[m.reason];
    return std::nullopt;
  }
  return GestureEvent{in.frame, in.device_ts, in.t_s, m.command,
                      std::clamp(1.0 - m.distance / options_.accept, 0.0, 1.0)};
}

std::optional<GestureEvent> GestureRecognizer::CheckStop(const GestureInput& in, double speed) {
  // Held since the last motion ended (or the hand appeared), for the hold time.
  const double since = std::max(still_since_, history_.empty() ? in.t_s : history_.front().t);
  if (!stop_armed_ || in.t_s - since < options_.stop_hold_s - 1e-6) return std::nullopt;
  // Still now: a gesture leaving rest on a smooth stroke moves a few
  // millimetres in its first 0.2 s, within the box, but already faster than
  // a hand held still.
  if (speed > options_.stop_still_speed_m_s) return std::nullopt;
  // Still: the palm's spread (10th to 90th percentile per axis, robust to the
  // palm centre's jitter) within the box, and no drift between the first and
  // the last quarter of the hold.
  std::array<std::vector<double>, 3> axis;
  std::vector<double> speeds;
  std::vector<size_t> window;
  int open = 0, measured = 0;
  double prev = in.t_s;
  for (size_t k = history_.size(); k-- > 0 && in.t_s - history_[k].t <= options_.stop_hold_s;) {
    if (prev - history_[k].t > options_.max_gap_s) return std::nullopt;  // not seen throughout
    prev = history_[k].t;
    for (int a = 0; a < 3; ++a) axis[a].push_back(history_[k].p[a]);
    speeds.push_back(history_[k].speed);
    // A frame the hand was missed in says nothing of whether it is open.
    measured += history_[k].measured;
    open += history_[k].measured && history_[k].tips >= options_.stop_min_tips;
    window.push_back(k);
  }
  const size_t n = window.size();
  if (n < 4) return std::nullopt;
  // Still throughout, but for the palm centre's jitter: the slow end of a
  // stroke or start of the next is no part of a hold.
  if (Percentile(speeds, 0.9) > options_.stop_still_speed_m_s) return std::nullopt;
  for (int a = 0; a < 3; ++a) {
    const std::vector<double> q = Percentiles(axis[a], {0.1, 0.9});
    if (q[1] - q[0] > options_.stop_box_m) return std::nullopt;
  }
  cv::Vec3d first(0, 0, 0), last(0, 0, 0);
  const size_t quarter = std::max<size_t>(1, n / 4);
  for (size_t k = 0; k < quarter; ++k) {
    last += history_[window[k]].p / static_cast<double>(quarter);  // window runs newest first
    first += history_[window[n - 1 - k]].p / static_cast<double>(quarter);
  }
  if (cv::norm(last - first) > options_.stop_drift_m) return std::nullopt;
  if (2 * measured < static_cast<int>(n) ||
      open < options_.stop_open_share * static_cast<double>(measured))
    return std::nullopt;
  stop_armed_ = false;
  return GestureEvent{in.frame, in.device_ts, in.t_s, "stop", 1.0};
}

nlohmann::json GestureScore::ToJson() const {
  return {{"gestures", gestures},
          {"correct", correct},
          {"recognised_share", recognised_share},
          {"false_commands", false_commands},
          {"non_gesture_minutes", non_gesture_minutes},
          {"false_per_minute", false_per_minute},
          {"latency_ms", {{"median", latency_median_ms}, {"max", latency_max_ms}}},
          {"confusion", confusion}};
}

GestureScore ScoreGestures(const std::vector<GestureEvent>& events, const CsvTable& labels,
                           int64_t frames, double fps, double late_s) {
  struct Label {
    int64_t start, end;
    std::string command;
    bool seen = false;
  };
  std::vector<Label> ls;
  const int c0 = labels.Column("start_frame"), c1 = labels.Column("end_frame"),
            c2 = labels.Column("command");
  const auto& known = GestureCommands();
  for (size_t r = 0; r < labels.rows(); ++r) {
    const double a = static_cast<double>(labels.Integer(r, c0, 0, kMaxFrame)),
                 b = static_cast<double>(labels.Integer(r, c1, 0, kMaxFrame));
    const std::string& c = labels.Text(r, c2);
    if (b < a)
      throw DataError({labels.path()}, "line " + std::to_string(r + 2) +
                                           ": start_frame and end_frame must be frame numbers, "
                                           "start <= end");
    if (c != "none" && std::find(known.begin(), known.end(), c) == known.end())
      throw DataError({labels.path()}, "line " + std::to_string(r + 2) + ": command '" + c +
                                           "' is not forward, backward, rotate_cw, rotate_ccw, "
                                           "stop or none");
    ls.push_back({static_cast<int64_t>(a), static_cast<int64_t>(b), c});
  }
  GestureScore s;
  for (const std::string& c : known) s.confusion[c];
  s.confusion["none"];
  const auto late = static_cast<int64_t>(std::ceil(late_s * fps));
  std::vector<double> latency;
  for (const GestureEvent& e : events) {
    Label* hit = nullptr;
    for (Label& l : ls)
      if (e.frame >= l.start && e.frame <= l.end + late && !(l.command != "none" && l.seen)) {
        hit = &l;
        break;
      }
    if (!hit || hit->command == "none") {
      ++s.false_commands;
      ++s.confusion["none"][e.command];
      continue;
    }
    hit->seen = true;
    ++s.confusion[hit->command][e.command];
    if (e.command == hit->command) {
      ++s.correct;
      latency.push_back(std::max(0.0, (e.frame - hit->end) * 1000.0 / fps));
    }
  }
  int64_t gesture_frames = 0;
  for (const Label& l : ls) {
    if (l.command == "none") continue;
    ++s.gestures;
    gesture_frames += l.end - l.start + 1;
    if (!l.seen) ++s.confusion[l.command]["missed"];
  }
  s.recognised_share = s.gestures ? static_cast<double>(s.correct) / s.gestures : 0.0;
  s.non_gesture_minutes = std::max<int64_t>(0, frames - gesture_frames) / fps / 60.0;
  s.false_per_minute = s.non_gesture_minutes > 0 ? s.false_commands / s.non_gesture_minutes : 0.0;
  if (!latency.empty()) {
    s.latency_median_ms = Percentile(latency, 0.5);
    s.latency_max_ms = *std::max_element(latency.begin(), latency.end());
  }
  return s;
}

std::string GestureMotionsCsv(const std::vector<GestureMotion>& motions) {
  std::string out = "start_s,end_s,extent_m,command,reason,distance,runner_up\n";
  char buf[256];
  for (const GestureMotion& m : motions) {
    auto num = [](double v) { return std::isfinite(v) ? v : -1.0; };
    std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f,%s,%s,%.4f,%.4f\n", m.start_s, m.end_s,
                  m.extent_m, m.match.command.c_str(), m.match.reason.c_str(),
                  num(m.match.distance), num(m.match.runner_up));
    out += buf;
  }
  return out;
}

std::string GestureEventsCsv(const std::vector<GestureEvent>& events) {
  std::string out = "frame,device_ts,command,score\n";
  char buf[128];
  for (const GestureEvent& e : events) {
    std::snprintf(buf, sizeof buf, "%lld,%u,%s,%.4f\n", static_cast<long long>(e.frame),
                  e.device_ts, e.command.c_str(), e.score);
    out += buf;
  }
  return out;
}

nlohmann::json NxtOptions::ToJson() const {
  return {{"left_port", left_port}, {"right_port", right_port}, {"power", power}};
}

bool NxtOptions::Check(std::string* error) const {
  OptionCheck c("nxt", error);
  c.That(left_port >= 0 && left_port <= 2, "left_port", left_port, "must be 0-2 (A-C)")
      .That(right_port >= 0 && right_port <= 2 && right_port != left_port, "right_port", right_port,
            "must be 0-2 (A-C) and differ from left_port")
      .That(power >= 1 && power <= 100, "power", power, "must be 1-100");
  return c.ok();
}

std::vector<uint8_t> NxtSetOutputState(uint8_t port, int8_t power, uint8_t mode, uint8_t regulation,
                                       int8_t turn_ratio, uint8_t run_state, uint32_t tacho_limit) {
  // A 2-byte little-endian length, then the 12-byte body.
  return {12,
          0,
          0x80,
          0x04,
          port,
          static_cast<uint8_t>(power),
          mode,
          regulation,
          static_cast<uint8_t>(turn_ratio),
          run_state,
          static_cast<uint8_t>(tacho_limit & 0xFF),
          static_cast<uint8_t>((tacho_limit >> 8) & 0xFF),
          static_cast<uint8_t>((tacho_limit >> 16) & 0xFF),
          static_cast<uint8_t>((tacho_limit >> 24) & 0xFF)};
}

std::vector<uint8_t> NxtCommandTelegrams(const std::string& command, const NxtOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw UsageError(why);
  int left = 0, right = 0;
  uint8_t mode = kNxtMotorOn | kNxtRegulated;
  if (command == "forward")
    left = right = o.power;
  else if (command == "backward")
    left = right = -o.power;
  else if (command == "rotate_cw")
    left = o.power, right = -o.power;
  else if (command == "rotate_ccw")
    left = -o.power, right = o.power;
  else if (command == "stop")
    mode |= kNxtBrake;
  else
    throw UsageError("NXT: unknown command '" + command + "'");
  const std::vector<uint8_t> l =
      NxtSetOutputState(static_cast<uint8_t>(o.left_port), static_cast<int8_t>(left), mode,
                        kNxtRegulationSpeed, 0, kNxtRunStateRunning, 0);
  const std::vector<uint8_t> r =
      NxtSetOutputState(static_cast<uint8_t>(o.right_port), static_cast<int8_t>(right), mode,
                        kNxtRegulationSpeed, 0, kNxtRunStateRunning, 0);
  std::vector<uint8_t> out(l.size() + r.size());
  for (size_t k = 0; k < l.size(); ++k) out[k] = l[k];
  for (size_t k = 0; k < r.size(); ++k) out[l.size() + k] = r[k];
  return out;
}

namespace {

cv::Scalar CommandColour(const std::string& command) {
  if (command == "forward") return {200, 110, 30};
  if (command == "backward") return {30, 130, 240};
  if (command == "rotate_cw") return {60, 160, 40};
  if (command == "rotate_ccw") return {160, 60, 150};
  if (command == "stop") return {40, 40, 210};
  return {170, 170, 170};
}

}  // namespace

cv::Mat3b DrawGestureTimeline(const std::vector<double>& palm_speed_m_s,
                              const std::vector<GestureEvent>& events, const CsvTable* labels) {
  cv::Mat3b img(360, 1000, cv::Vec3b(255, 255, 255));
  const double frames = std::max<double>(1, static_cast<double>(palm_speed_m_s.size()) - 1);
  double top = 0.5;
  for (double v : palm_speed_m_s)
    if (std::isfinite(v)) top = std::max(top, v);
  top = std::ceil(top * 4) / 4;
  TracePlot plot(img(cv::Rect(0, 0, img.cols, 300)), 0, frames, 0, top,
                 std::string("gestures: palm speed (m/s), commands as they fired") +
                     (labels ? "; bars: the labels" : ""),
                 "frame");
  plot.YTicks(top > 1.0 ? 0.5 : 0.25, "%.2f");
  plot.XTicksRound(8, "%.0f");
  for (const GestureEvent& e : events) {
    const double x = static_cast<double>(e.frame);
    plot.Mark(x, CommandColour(e.command));
  }
  std::vector<double> x(palm_speed_m_s.size());
  for (size_t k = 0; k < x.size(); ++k) x[k] = static_cast<double>(k);
  plot.Line(x, palm_speed_m_s, {60, 60, 60}, 1);
  int row = 0;
  for (const GestureEvent& e : events) {
    plot.Text(e.command, {plot.X(static_cast<double>(e.frame)) + 2, 40 + 14 * (row++ % 3)},
              CommandColour(e.command));
  }
  if (labels) {
    const int c0 = labels->Column("start_frame"), c1 = labels->Column("end_frame"),
              c2 = labels->Column("command");
    for (size_t r = 0; r < labels->rows(); ++r) {
      const double a = static_cast<double>(labels->Integer(r, c0, 0, kMaxFrame)),
                   b = static_cast<double>(labels->Integer(r, c1, 0, kMaxFrame));
      const std::string& c = labels->Text(r, c2);
      const int u0 = plot.X(a), u1 = std::max(plot.X(b), u0 + 1);
      cv::rectangle(img, {u0, 318}, {u1, 332}, CommandColour(c), cv::FILLED);
      cv::putText(img, c, {u0, 348}, cv::FONT_HERSHEY_SIMPLEX, 0.35, CommandColour(c), 1,
                  cv::LINE_AA);
    }
  }
  return img;
}

}  // namespace depthgrasp
