#include "tracking/tracker.h"

#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/stats.h"

namespace depthgrasp {
namespace {

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// A TrackFrame stamped with the frame's identity and times.
TrackFrame StartFrame(const RawFrame& frame, FrameClock* clock) {
  TrackFrame out;
  out.frame = frame.index;
  out.device_ts = frame.device_ts;
  out.host_s = frame.host_s;
  out.t_s = clock->Seconds(frame);
  return out;
}

// Whether a map of points by name holds both fingertips a frame is tracked by.
template <typename Points>
bool HasThumbAndIndex(const Points& points) {
  return points.count("thumb_tip") && points.count("index_tip");
}

// Which hand the track is: decided once its tracked frames agree (a running
// mean of their votes beyond +-0.5, after five votes), and kept until they
// clearly turn (the mean beyond 0.5 the other way: 14 votes in a row from a
// settled one).
// A frame votes with the side of the index its thumb is on (HandSide) and the
// way the palm faces: towards the camera where the thumb's tip is in front of
// the palm centre (the thumb rests out of the palm, and opposes it), away
// where it is behind; a frame whose thumb is within kFacingM of the palm's
// depth has no vote.
class ChiralityVote {
 public:
  static constexpr double kFacingM = 0.01;
  int chirality() const { return chirality_; }
  void Add(const HandObservation& obs) {
    const auto thumb = obs.points.find("thumb_tip"), index = obs.points.find("index_tip"),
               palm = obs.points.find("palm_center");
    if (thumb == obs.points.end() || index == obs.points.end() || palm == obs.points.end()) return;
    const double dz = thumb->second.position_m[2] - palm->second.position_m[2];
    const int side =
        hand::HandSide(thumb->second.pixel, index->second.pixel, obs.features.palm_pixel);
    if (std::abs(dz) < kFacingM || side == 0) return;
    // A right hand palm to the camera has its thumb clockwise of the index.
    const int vote = dz < 0 ? side : -side;
    mean_ = 0.9 * mean_ + 0.1 * vote;
    if (++votes_ >= 5 && std::abs(mean_) > 0.5) chirality_ = mean_ > 0 ? 1 : -1;
  }
  void Reset() { *this = ChiralityVote(); }

 private:
  double mean_ = 0;
  int votes_ = 0;
  int chirality_ = 0;
};

// The palm's size over the last frames. A palm keeps its size: an inscribed
// circle under 0.9 of its median over the last five frames was cut short (by
// the curled fingers' shadows, or a gap between fingers), and its centre moved
// with it, by a centimetre on a pinching hand. Such a palm centre is reported
// as measured but not filtered: the filter coasts through it. A palm turning
// edge-on shrinks too, but the median follows it within three frames.
class PalmSize {
 public:
  // Whether a palm of radius r_m (m) is as large as the last frames'; it is
  // then one of them.
  bool Plausible(double r_m) {
    bool plausible = true;
    if (recent_.size() >= kMinFrames) {
      std::array<double, kFrames> r{};
      std::copy(recent_.begin(), recent_.end(), r.begin());
      plausible =
          r_m >=
          kMinShare * OrderStatistic(r.begin(), r.begin() + static_cast<long>(recent_.size()), 0.5);
    }
    recent_.push_back(r_m);
    if (recent_.size() > kFrames) recent_.pop_front();
    return plausible;
  }
  void Reset() { recent_.clear(); }

 private:
  static constexpr size_t kFrames = 5, kMinFrames = 3;
  static constexpr double kMinShare = 0.9;
  std::deque<double> recent_;
};

// Whether the frame is left for tracking: while the background is learned it is
// not. With a learned background, `z` is the frame's depth with only the
// foreground kept, or, given `foreground`, the whole frame's with the
// foreground's mask there.
bool ForegroundDepth(const DepthFrame& frame, BackgroundModel* background, cv::Mat1f* z,
                     cv::Mat1b* foreground = nullptr) {
  *z = frame.depth();  // the frame's, shared: read only
  if (!background->learning()) {
    if (!background->ready()) return true;
    background->Uncover(*z);
    if (foreground) {
      *foreground = background->Foreground(*z);
    } else {
      *z = z->clone();  // the frame's depth stays whole for the overlay
      background->Apply(z);
    }
    return true;
  }
  background->Learn(*z);
  return false;
}

const cv::Mat1f kNoDepth;

class HandTrackerImpl : public Tracker {
 public:
  HandTrackerImpl(const Calibration& c, const TrackerOptions& o)
      : detector_(c.depth_camera, o.detector),
        smoother_(o.kalman),
        background_(o.background),
        mirrored_(o.mirrored),
        fx_(c.depth_camera.fx),
        hint_life_s_(o.kalman.max_coast_s) {}
  std::vector<std::string> PointNames() const override { return HandPointNames(); }
  const HandObservation& last_observation() const override { return obs_; }
  const cv::Mat1f& last_depth() const override { return searched_ ? z_ : kNoDepth; }

  TrackFrame Process(const DepthFrame& frame) override {
    const double t0 = ThreadCpuMs();
    const RawFrame& raw = frame.raw();
    TrackFrame out = StartFrame(raw, &clock_);
    searched_ = false;
    // Last frame's identities say where thumb and index are only while the
    // hand cannot have moved far: no longer than the filter coasts (frames
    // far apart in time, a recording's gap).
    if (hint_ && out.t_s - hint_t_s_ > hint_life_s_) hint_.reset();
    if (background_.options().enabled()) {
      // The whole depth is kept: what lies around the foreground tells a
      // hand's edge from where the foreground ends on a surface.
      searched_ = ForegroundDepth(frame, &background_, &z_, &foreground_);
      obs_ = searched_ ? detector_.Detect(z_, foreground_, hint_) : LearningFrame(z_);
    } else {
      // Raw codes are converted only where the detector looks.
      obs_ = raw.encoding == DepthEncoding::kRaw11
                 ? detector_.Detect(raw.depth, frame.table(), hint_)
                 : detector_.Detect(frame.depth(), hint_);
    }
    std::map<std::string, cv::Vec3d> measured;
    for (const auto& [name, p] : obs_.points) measured[name] = p.position_m;
    if (const auto palm = measured.find("palm_center"); palm != measured.end())
      if (!palm_size_.Plausible(obs_.features.palm_radius_px * palm->second[2] / fx_))
        measured.erase(palm);
    const bool tips = HasThumbAndIndex(obs_.points);
    const auto filtered = smoother_.Update(out.t_s, measured, HandPointNames());
    for (const auto& name : HandPointNames()) {
      TrackedPoint tp;
      if (const auto it = filtered.find(name); it != filtered.end()) tp.filtered = it->second;
      if (const auto it = obs_.points.find(name); it != obs_.points.end()) {
        tp.raw_m = it->second.position_m;
        tp.pixel = it->second.pixel;
      }
      out.points[name] = tp;
    }
    const bool have_filtered = HasThumbAndIndex(filtered);
    if (tips) {
      out.status = TrackStatus::kTracked;
      hint_ = obs_.identity;
      hint_t_s_ = out.t_s;
      was_tracking_ = true;
      chirality_.Add(obs_);
    } else if (have_filtered) {
      out.status = TrackStatus::kCoasting;
    } else if (was_tracking_ && obs_.hand_found && measured.count("palm_center") &&
               filtered.count("palm_center")) {
      // The tracked hand's fingers closed (a fist, or held together with no
      // valley between them): its palm, measured, is still followed, and
      // nothing else is reported.
      out.status = TrackStatus::kPalm;
      for (auto& [name, tp] : out.points)
        if (name != "palm_center") tp.filtered.reset();
      hint_.reset();
    } else {
      // Lost: a hand was being tracked and is gone; no hand: nothing hand-like has been seen since.
      out.status = was_tracking_ && obs_.hand_found ? TrackStatus::kLost : TrackStatus::kNoHand;
      // A point still coasting on its own is no hand's: nothing is reported.
      for (auto& [name, tp] : out.points) tp.filtered.reset();
      if (!obs_.hand_found) was_tracking_ = false, chirality_.Reset();
      hint_.reset();
      palm_size_.Reset();
    }
    // A mirrored image shows the other hand.
    out.chirality = mirrored_ ? -chirality_.chirality() : chirality_.chirality();
    out.cpu_ms = ThreadCpuMs() - t0;
    return out;
  }

 private:
  // A frame the background learns from: nothing is tracked. The detector looks
  // at the whole depth only to say whether a hand is in view, which the
  // background will then hold and cut off wherever it stays.
  HandObservation LearningFrame(const cv::Mat1f& z) const {
    const HandObservation seen = detector_.Detect(z);
    HandObservation out;
    out.rejected = HasThumbAndIndex(seen.points) ? kHandWhileLearning : kLearning;
    return out;
  }

  HandDetector detector_;
  KalmanSmoother smoother_;
  BackgroundModel background_;
  cv::Mat1f z_;
  cv::Mat1b foreground_;
  bool searched_ = false;
  FrameClock clock_;
  HandObservation obs_;
  std::optional<IdentityHint> hint_;
  double hint_t_s_ = 0;
  bool was_tracking_ = false;
  ChiralityVote chirality_;
  bool mirrored_;
  double fx_;
  double hint_life_s_;
  PalmSize palm_size_;
};

class ClosestPointTracker : public Tracker {
 public:
  ClosestPointTracker(const Calibration& c, const TrackerOptions& o)
      : projector_(c.depth_camera),
        options_(o),
        smoother_(o.kalman),
        background_(o.background),
        fx_(c.depth_camera.fx),
        fy_(c.depth_camera.fy) {}
  std::vector<std::string> PointNames() const override { return {"closest"}; }
  const HandObservation& last_observation() const override { return obs_; }
  const cv::Mat1f& last_depth() const override { return searched_ ? z_ : kNoDepth; }

  TrackFrame Process(const DepthFrame& frame) override {
    const double t0 = ThreadCpuMs();
    TrackFrame out = StartFrame(frame.raw(), &clock_);
    searched_ = ForegroundDepth(frame, &background_, &z_);
    const cv::Mat1f& z = z_;
    const auto& d = options_.detector.segment;
    cv::Mat1b valid = (z >= d.near_m) & (z <= d.far_m);
    if (!searched_) valid.setTo(0);
    if (options_.closest_min_blob_m2 > 0) {
      // Speckle and thin edges are no surface to follow: each connected region's
      // area in square metres is the sum of its pixels' footprints, (z/fx)(z/fy).
      cv::Mat1i labels;
      const int n = cv::connectedComponents(valid, labels, 8, CV_32S);
      std::vector<double> area(static_cast<size_t>(n), 0.0);
      const double per_px = 1.0 / (fx_ * fy_);
      for (int v = 0; v < valid.rows; ++v)
        for (int u = 0; u < valid.cols; ++u)
          if (valid(v, u)) area[static_cast<size_t>(labels(v, u))] += z(v, u) * z(v, u) * per_px;
      for (int v = 0; v < valid.rows; ++v)
        for (int u = 0; u < valid.cols; ++u)
          if (valid(v, u) && area[static_cast<size_t>(labels(v, u))] < options_.closest_min_blob_m2)
            valid(v, u) = 0;
    }
    std::vector<std::pair<float, cv::Point>> px;
    for (int v = 0; v < z.rows; ++v)
      for (int u = 0; u < z.cols; ++u)
        if (valid(v, u)) px.push_back({z(v, u), {u, v}});
    obs_ = HandObservation();
    std::map<std::string, cv::Vec3d> measured;
    if (static_cast<int>(px.size()) >= options_.closest_pixels) {
      const auto k = px.begin() + options_.closest_pixels;
      std::nth_element(px.begin(), k, px.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      // The mean of the nearest pixels' 3D points: one noisy pixel cannot move it far.
      cv::Vec3d sum(0, 0, 0);
      cv::Point2f pix(0, 0);
      for (auto it = px.begin(); it != k; ++it) {
        const cv::Vec2f n = projector_.rays()(it->second.y, it->second.x);
        sum += cv::Vec3d(n[0] * it->first, n[1] * it->first, it->first);
        pix += cv::Point2f(static_cast<float>(it->second.x), static_cast<float>(it->second.y));
      }
      const double nk = options_.closest_pixels;
      obs_.hand_found = true;
      obs_.points["closest"] = {pix * static_cast<float>(1.0 / nk), sum / nk};
      measured["closest"] = sum / nk;
    }
    const auto filtered = smoother_.Update(out.t_s, measured, {"closest"});
    TrackedPoint tp;
    if (filtered.count("closest")) tp.filtered = filtered.at("closest");
    if (obs_.hand_found) {
      tp.raw_m = obs_.points["closest"].position_m;
      tp.pixel = obs_.points["closest"].pixel;
    }
    out.points["closest"] = tp;
    out.status = obs_.hand_found ? TrackStatus::kTracked
                 : tp.filtered   ? TrackStatus::kCoasting
                                 : TrackStatus::kNoHand;
    out.cpu_ms = ThreadCpuMs() - t0;
    return out;
  }

 private:
  BackProjector projector_;
  TrackerOptions options_;
  KalmanSmoother smoother_;
  BackgroundModel background_;
  double fx_, fy_;
  cv::Mat1f z_;
  bool searched_ = false;
  FrameClock clock_;
  HandObservation obs_;
};

}  // namespace

bool TrackerOptions::Check(std::string* error) const {
  OptionCheck c("tracker", error);
  c.That(kind == "hand" || kind == "closest", "kind", kind, "expected hand or closest")
      .Ge("closest_pixels", closest_pixels, 1)
      .Ge("closest_min_blob_m2", closest_min_blob_m2, 0.0)
      .Nested(c.ok() && detector.Check(error))
      .Nested(c.ok() && kalman.Check(error))
      .Nested(c.ok() && background.Check(error));
  return c.ok();
}

nlohmann::json TrackerOptions::ToJson() const {
  const auto& k = kalman;
  return {{"kind", kind},
          {"closest_pixels", closest_pixels},
          {"closest_min_blob_m2", closest_min_blob_m2},
          {"mirrored", mirrored},
          {"background", background.ToJson()},
          {"detector", detector.ToJson()},
          {"kalman",
           {{"model", k.manoeuvre_jerk_noise > 0 || k.gentle_jerk_noise > 0
                          ? "IMM of a constant-velocity model (steady) and constant-acceleration "
                            "models (gentle, manoeuvre; those with a jerk noise above 0)"
                          : "constant velocity"},
            {"accel_noise", k.accel_noise},
            {"gentle_jerk_noise", k.gentle_jerk_noise},
            {"manoeuvre_jerk_noise", k.manoeuvre_jerk_noise},
            {"switch_probability", k.switch_probability},
            {"outlier_probability", k.outlier_probability},
            {"measurement_sigma_m", k.measurement_sigma_m},
            {"measurement_noise",
             k.adaptive_noise ? "estimated per point from the scatter of its last second of "
                                "measurements, starting at measurement_sigma_m"
                              : "fixed at measurement_sigma_m"},
            {"max_accel_m_s2", k.max_accel_m_s2},
            {"max_coast_s", k.max_coast_s},
            {"max_coast_sigma_m", k.max_coast_sigma_m},
            {"max_speed_m_s", k.max_speed_m_s},
            {"coast_slack_m", k.coast_slack_m},
            {"gate_m", k.gate_m}}},
          {"clock",
           "device_ts unwrapped, in seconds from the first frame (t_s); host_s where the device "
           "clock stalls or "
           "jumps by more than 1 s"}};
}

std::unique_ptr<Tracker> MakeTracker(const Calibration& calibration,
                                     const TrackerOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  if (options.kind == "closest") return std::make_unique<ClosestPointTracker>(calibration, options);
  return std::make_unique<HandTrackerImpl>(calibration, options);
}

}  // namespace depthgrasp
