// The hand tracker on the synthetic sequences, scored against their ground truth.
#include <fstream>

#include "camera/calibration.h"
#include "core/stats.h"
#include "pipeline/track.h"
#include "synth/recording.h"
#include "test_util.h"
#include "tracking/labels.h"

namespace depthgrasp {
namespace {

using test::TempDir;

// The synthetic scene `scene` (seed 1 unless given) rendered into dir/scene,
// with the hand at hand_scale times the default's size (0: the scene's own),
// through `sensor`.
std::filesystem::path Render(const std::string& scene, const TempDir& dir, double hand_scale = 0,
                             uint32_t seed = 1, const synth::SensorOptions& sensor = {}) {
  synth::SynthOptions s;
  s.scene = scene;
  s.hand_scale = hand_scale;
  s.seed = seed;
  s.sensor = sensor;
  s.output = dir / (hand_scale > 0 ? scene + "-" + std::to_string(hand_scale) : scene);
  synth::RunSynth(s);
  return s.output;
}

// The recording `rec` tracked (with the defaults unless `tracker` is given)
// into dir/track-`tag` and scored against its ground truth into dir/eval-`tag`.
Evaluation TrackAndScoreRecording(const std::filesystem::path& rec, const TempDir& dir,
                                  const std::string& tag, nlohmann::json* summary = nullptr,
                                  const TrackerOptions& tracker = {}) {
  TrackOptions t;
  t.tracker = tracker;
  t.input = rec;
  t.calibration = (rec / "calibration.yaml").string();
  t.output = dir / ("track-" + tag);
  const TrackSummary ts = RunTrack(t);
  if (summary) *summary = ts.ToJson();
  EvaluateOptions e;
  e.track = t.output;
  e.groundtruth = rec / "groundtruth.csv";
  e.output = dir / ("eval-" + tag);
  return RunEvaluate(e);
}

Evaluation TrackAndScore(const std::string& scene, const TempDir& dir,
                         nlohmann::json* summary = nullptr) {
  return TrackAndScoreRecording(Render(scene, dir), dir, scene, summary);
}

// The first `n` rows of a CSV file.
CsvTable FirstRows(const std::filesystem::path& path, size_t n) {
  std::ifstream in(path);
  std::string text, line;
  for (size_t i = 0; i <= n && std::getline(in, line); ++i) text += line + "\n";
  return CsvTable::Parse(text, path.string());
}

void ExpectAcceptance(const Evaluation& ev, const std::string& scene, double p95_mm = 25.0) {
  EXPECT_LE(ev.tips_3d_mm.median, 10.0) << scene;
  EXPECT_LE(ev.tips_3d_mm.p95, p95_mm) << scene;
  EXPECT_GE(ev.frames_both_tips_detected, 0.98 * ev.frames_both_tips_visible) << scene;
  EXPECT_LE(ev.identity_swaps, 0.01 * ev.frames_both_tips_detected) << scene;
  EXPECT_GT(ev.frames_both_tips_visible, 100) << scene;
  for (const char* tip : {"thumb_tip", "index_tip"}) {
    const PointEvaluation& p = ev.points.at(tip);
    // Jitter over the whole sequence holds the motion's own second differences:
    // the filter is held to halving it where the hand is at rest (ExpectFilterHelps).
    EXPECT_LT(p.jitter_filtered_mm, p.jitter_raw_mm) << scene << " " << tip;
    EXPECT_LE(std::abs(p.lag_frames), 1) << scene << " " << tip;
  }
}

// The filter makes no tip's or palm centre's median or p95 worse than its
// measurements' on the frames that have a measurement (the frames it coasts
// through have no raw error to compare with): the 95 % interval of filtered
// minus raw reaches down to zero or below. And it halves the tips' jitter
// where the hand is at rest.
void ExpectFilterHelps(const Evaluation& ev, const std::string& scene) {
  for (const char* tip : {"thumb_tip", "index_tip", "palm_center"}) {
    const PointEvaluation& p = ev.points.at(tip);
    for (const auto& [stat, d] :
         {std::pair{"median", p.filter_effect_median_mm}, std::pair{"p95", p.filter_effect_p95_mm}})
      EXPECT_LE(d.low, 0.0) << scene << " " << tip << " " << stat << ": filtered minus raw "
                            << d.value << " mm, 95 % interval " << d.low << ".." << d.high;
    if (p.rest_frames < 20 || tip == std::string("palm_center")) continue;
    EXPECT_LE(p.jitter_rest_filtered_mm, 0.5 * p.jitter_rest_raw_mm) << scene << " " << tip;
  }
}

TEST(TrackerAcceptance, OpenHand) {
  DG_RELEASE_ONLY();
  TempDir dir;
  const Evaluation ev = TrackAndScore("open-hand", dir);
  ExpectAcceptance(ev, "open-hand");
  // The palm centre's filtered median is 0.02 mm above its measurements'
  // (1.38 against 1.36 mm; 2.05 and 2.13 mm before its circle was centred on
  // its ridge), well within its interval (-0.07..+0.16 mm); its p95 is below
  // theirs (3.7 against 3.9 mm).
  ExpectFilterHelps(ev, "open-hand");
  EXPECT_LE(ev.points.at("palm_center").raw_error_3d_mm.median, 1.6);
  EXPECT_LE(ev.points.at("palm_center").raw_error_3d_mm.p95, 4.5);
  // Precision where the view is easy: the measured thumb (1.6 mm here) within
  // 2 mm (median), the index (1.65 mm, its frames with the fingers closed and
  // curled included) within 2.2 mm. Its cap's centre is that of the circle
  // most of the cap lies on: fitted to the whole cap, as before, the notch
  // beside the middle finger pulled it off, to 2.6 mm.
  EXPECT_LE(ev.points.at("thumb_tip").raw_error_3d_mm.median, 2.0);
  EXPECT_LE(ev.points.at("index_tip").raw_error_3d_mm.median, 2.2);
  // Closed fingers: the index's end beside the longer middle finger's (10 mm
  // at the p95 here, 21 mm when the middle's end was taken for it).
  EXPECT_LE(ev.points.at("index_tip").raw_error_3d_mm.p95, 12.0);
}

// The precision target through a sensor closer to the real one's block
// matching: axial noise shared by neighbouring pixels (a 2 px Gaussian) and
// nearer surfaces 1 px wider at depth edges. Seed 2 there put the index at
// 3.6 mm (median) while its cap was fitted whole; now 2.7 mm.
TEST(TrackerAcceptance, OpenHandThroughAnotherSensorModel) {
  DG_RELEASE_ONLY();
  TempDir dir;
  synth::SensorOptions block_matching;
  block_matching.noise_correlation_px = 2;
  block_matching.edge_dilation_px = 1;
  const Evaluation ev =
      TrackAndScoreRecording(Render("open-hand", dir, 0, 2, block_matching), dir, "block-matching");
  ExpectAcceptance(ev, "open-hand, block matching");
  EXPECT_LE(ev.points.at("thumb_tip").raw_error_3d_mm.median, 3.0);
  EXPECT_LE(ev.points.at("index_tip").raw_error_3d_mm.median, 3.0);
}

// Fast motion between rests: the filter must not lag, nor be worse than the
// measurements anywhere, and must still halve their jitter at rest.
TEST(TrackerAcceptance, Wave) {
  DG_RELEASE_ONLY();
  TempDir dir;
  const Evaluation ev = TrackAndScore("wave", dir);
  ExpectAcceptance(ev, "wave");
  ExpectFilterHelps(ev, "wave");
  // On the wave the filter is nearer the truth than its measurements at both
  // tips, in median and p95 (by 0.05-0.4 mm), beyond its intervals at the
  // index's median (-0.11 mm). The palm centre's error is mostly its bias,
  // which no filter removes: its filtered median is 0.01 mm above its
  // measurements' (1.28 against 1.27 mm), well within its interval, and its
  // p95 0.4 mm below.
  for (const char* point : {"thumb_tip", "index_tip"}) {
    const PointEvaluation& p = ev.points.at(point);
    EXPECT_LE(p.measured_frames_error_3d_mm.median, p.raw_error_3d_mm.median) << point;
    EXPECT_LE(p.measured_frames_error_3d_mm.p95, p.raw_error_3d_mm.p95) << point;
  }
  const PointEvaluation& palm = ev.points.at("palm_center");
  EXPECT_LE(palm.measured_frames_error_3d_mm.median, palm.raw_error_3d_mm.median + 0.05);
  EXPECT_LE(palm.measured_frames_error_3d_mm.p95, palm.raw_error_3d_mm.p95);
  EXPECT_LT(ev.points.at("index_tip").filter_effect_median_mm.high, 0.0);
  EXPECT_GE(ev.points.at("index_tip").rest_frames, 40);  // both rests are scored
}

// A hand waving hello (1.0-1.6 Hz, the tips at up to 2 m/s): the filter is
// no worse than its measurements at any point, in median or p95, and halves
// their jitter at rest before and after. Seeds 1-4 and the other scenes'
// seeds 1-2 set the filter; these are others. Before the noise was read from
// fourth differences, the filtered index was 1.1 mm from the truth at the
// median and 7.7 mm at the p95, against 0.5 and 1.1 mm measured.
TEST(TrackerAcceptance, FastWave) {
  DG_RELEASE_ONLY();
  for (uint32_t seed : {5, 6, 7}) {
    TempDir dir;
    const std::string tag = "wave-fast, seed " + std::to_string(seed);
    const Evaluation ev =
        TrackAndScoreRecording(Render("wave-fast", dir, 0, seed), dir, "wave-fast");
    // ExpectAcceptance but its jitter over the whole sequence, which here is
    // the wave's own second differences (4-7 mm a frame), the same filtered
    // or not.
    EXPECT_LE(ev.tips_3d_mm.median, 10.0) << tag;
    EXPECT_LE(ev.tips_3d_mm.p95, 25.0) << tag;
    EXPECT_GE(ev.frames_both_tips_detected, 0.98 * ev.frames_both_tips_visible) << tag;
    EXPECT_LE(ev.identity_swaps, 0.01 * ev.frames_both_tips_detected) << tag;
    ExpectFilterHelps(ev, tag);
    for (const char* point : {"thumb_tip", "index_tip"}) {
      const PointEvaluation& p = ev.points.at(point);
      EXPECT_LE(p.measured_frames_error_3d_mm.median, p.raw_error_3d_mm.median) << tag << point;
      EXPECT_LE(std::abs(p.lag_frames), 0) << tag << point;
      EXPECT_GE(p.rest_frames, 40) << tag << point;
    }
  }
}

// The filter check can fail: one constant-velocity filter (the steady model
// alone, like a single cv::KalmanFilter) lags behind the wave's sweeps. It is
// found worse than its measurements at both tips and the palm, in median and
// p95 (thumb +2.1 and +5.5 mm, index +1.4 and +5.6 mm), where the models
// mixed are not.
TEST(TrackerAcceptance, TheFilterCheckFindsALaggingFilter) {
  DG_RELEASE_ONLY();
  TempDir dir;
  TrackerOptions steady;
  steady.kalman.SteadyModelOnly();
  const Evaluation ev = TrackAndScoreRecording(Render("wave", dir), dir, "steady", nullptr, steady);
  for (const char* point : {"thumb_tip", "index_tip", "palm_center"}) {
    const PointEvaluation& p = ev.points.at(point);
    EXPECT_GT(p.filter_effect_median_mm.low, 0.0) << point;
    EXPECT_GT(p.filter_effect_p95_mm.low, 0.0) << point;
  }
  EXPECT_GT(ev.points.at("thumb_tip").filter_effect_p95_mm.value, 2.0);
}

TEST(TrackerAcceptance, Pinch) {
  DG_RELEASE_ONLY();
  TempDir dir;
  nlohmann::json summary;
  const Evaluation ev = TrackAndScore("pinch", dir, &summary);
  ExpectAcceptance(ev, "pinch");
  EXPECT_EQ(summary["frames"], 210);
  // The index tip, a sphere in front of its finger, joins the finger's
  // silhouette across the sensor's shadow (3 mm at the p95; 39 mm when the
  // shadow cut it off and the finger's end was taken for the tip).
  EXPECT_LE(ev.points.at("index_tip").raw_error_3d_mm.p95, 5.0);
  // The palm centre's depth from its whole inscribed disc (44 mm at the p95
  // when it was sampled at the disc's centre, where the curled fingers cross
  // in front of the palm), the disc where the curled fingers' shadows cut
  // into the palm's side filled in: within 18 mm at the p95 (16.0 mm
  // measured; 20 mm measured when the shadows cut the disc short and its
  // centre jumped by a centimetre from frame to frame). The circle's centre
  // in the middle of its ridge: within 4 mm at the median (3.4 mm; 4.7 mm
  // with the single largest distance). The filter coasts through the frames
  // whose circle was cut short (its radius under 0.9 of the last frames'):
  // within 13 mm at the p95 (9.8 mm; 16.5 mm when it took them).
  EXPECT_LE(ev.points.at("palm_center").raw_error_3d_mm.p95, 18.0);
  EXPECT_LE(ev.points.at("palm_center").raw_error_3d_mm.median, 4.0);
  EXPECT_LE(ev.points.at("palm_center").error_3d_mm.p95, 13.0);
  // The thumb's filtered p95 is 0.08 mm above its measurements' (3.5 mm),
  // within its interval (-0.30..+0.09 mm). With the steady and the manoeuvre
  // model alone, without the gentle one, the palm's filtered median was
  // 0.5 mm above its measurements' on the fast pinch.
  ExpectFilterHelps(ev, "pinch");
}

// The pinch in half the time, and with the index bending towards the sensor
// while carrying: thumb and index found in every frame, without swaps, the
// thumb within millimetres. The fast pinch's index is within 5 mm at the p95
// (2 mm here). Curled towards the camera, the index's outline ends on its
// middle joint; its tip is found inside the silhouette, where it steps back
// to the hand behind it: within 8 mm at the p95 (3.8 mm here; 35 mm when it
// was reported on the joint). Where it starts and ends its bend its joint is
// less than a finger's width nearer than the outline's end, and its front,
// seen end-on, a finger's radius nearer: 9.3 mm before that front was looked
// for.
TEST(TrackerAcceptance, PinchFastAndTowardTheCamera) {
  DG_RELEASE_ONLY();
  for (const char* scene : {"pinch-fast", "pinch-toward"}) {
    TempDir dir;
    const Evaluation ev = TrackAndScore(scene, dir);
    EXPECT_GE(ev.frames_both_tips_detected, 0.98 * ev.frames_both_tips_visible) << scene;
    EXPECT_EQ(ev.identity_swaps, 0) << scene;
    EXPECT_LE(ev.tips_3d_mm.median, 3.0) << scene;
    EXPECT_LE(ev.points.at("thumb_tip").error_3d_mm.p95, 5.0) << scene;
    EXPECT_LE(ev.points.at("index_tip").error_3d_mm.p95,
              scene == std::string("pinch-fast") ? 5.0 : 8.0)
        << scene;
    ExpectFilterHelps(ev, scene);
  }
}

// Hands from small to large: the detector's anatomical limits (finger and
// palm widths, reach) hold for hands 0.8-1.15 times the default's size. The
// pinch at both ends of what can pinch the cube (0.8 and 1.1): both tips in
// 95 % of the frames (96 % at 1.1: 8 frames with no valley between fingers;
// in the one looked at, a bump on the thumb's inner side was taken for a
// shorter finger's end and rejected as no fingertip), no swaps, the index
// within 8 mm at the p95 (6.6 mm at 0.8: the finger's radius, 9 mm in the
// detector, is 7 mm there). At 1.1 the index's bent end does not face the
// palm: the step from it towards the palm left the finger (160 mm p95 and
// the tips swapped for the last 2 s before its end's own surface was taken).
// The open hand at 0.55-1.2 m: both tips in 90 % of the frames that show
// them (the large hand's fingers leave the image at 0.55 m), without swaps.
TEST(TrackerAcceptance, HandSizes) {
  DG_RELEASE_ONLY();
  struct Case {
    const char* scene;
    double scale, detection, median_mm, p95_mm, index_raw_p95_mm;
  };
  for (const Case& c :
       {Case{"pinch", 0.8, 0.95, 3.0, 10.0, 8.0}, Case{"pinch", 1.1, 0.95, 3.0, 10.0, 8.0},
        Case{"open-hand", 0.85, 0.9, 4.0, 25.0, 25.0},
        Case{"open-hand", 1.15, 0.9, 4.0, 25.0, 25.0}}) {
    TempDir dir;
    const std::string tag = std::string(c.scene) + " at hand scale " + std::to_string(c.scale);
    const Evaluation ev = TrackAndScoreRecording(Render(c.scene, dir, c.scale), dir, c.scene);
    EXPECT_GE(ev.frames_both_tips_detected, c.detection * ev.frames_both_tips_visible) << tag;
    EXPECT_GT(ev.frames_both_tips_visible, 200) << tag;
    EXPECT_EQ(ev.identity_swaps, 0) << tag;
    EXPECT_LE(ev.tips_3d_mm.median, c.median_mm) << tag;
    EXPECT_LE(ev.tips_3d_mm.p95, c.p95_mm) << tag;
    EXPECT_LE(ev.points.at("index_tip").raw_error_3d_mm.p95, c.index_raw_p95_mm) << tag;
  }
}

// Fingers at the camera, an occluder crossing, the palm near the body, the
// hand over a table: 70 % of the frames that show both tips are tracked (81 %
// here: the occluder's, the body's and the table's parts almost all, the
// fingers-at-the-camera part half), within 30 mm at the p95. Where the
// scene cuts from one part to the next the whole hand jumps 10 cm in a frame;
// the filter takes it there and then (it held every point back for a frame,
// 100 mm off, when it judged each alone). Its p95 on the measured frames
// (thumb 12.4, index 16.4 mm) is below the measurements' (13.4 and 18.0 mm
// here), and so is its palm's (43.1 and 43.2 mm).
// The one acceptance run kept under the sanitizers (the others run in the
// Release suite): its scene takes every path of the search, occluders,
// surfaces, losses, the jump and coasting.
TEST(TrackerAcceptance, HardCases) {
  TempDir dir;
  const Evaluation ev = TrackAndScore("hard-cases", dir);
  EXPECT_GE(ev.frames_both_tips_detected, 0.70 * ev.frames_both_tips_visible);
  EXPECT_LE(ev.tips_3d_mm.p95, 30.0);
  EXPECT_LE(ev.identity_swaps, 1);
  ExpectFilterHelps(ev, "hard-cases");
  // Its first 2.5 s, the fingers pointing at the camera (75 frames): both
  // tips in 45 % of the frames (48 % here; 29 % before fingertips seen
  // end-on, the fronts of finger-sized caps in depth, were looked for where
  // the outline shows no valley), within 30 mm at the p95 (25 mm; 43 mm
  // before).
  const Evaluation at_camera =
      EvaluateTrack(FirstRows(dir / "track-hard-cases" / "track.csv", 75),
                    FirstRows(dir / "hard-cases" / "groundtruth.csv", 75),
                    ReadCalibration(dir / "hard-cases" / "calibration.yaml").depth_camera, nullptr);
  EXPECT_EQ(at_camera.frames_both_tips_visible, 75);
  EXPECT_GE(at_camera.frames_both_tips_detected, 0.45 * at_camera.frames_both_tips_visible);
  EXPECT_LE(at_camera.tips_3d_mm.p95, 30.0);
}

// `scene` rendered with `seed`, tracked and scored: both tips found in at
// least `detection` of the frames that show them, their p95 error at most
// `p95_mm`, at most `swaps` identity swaps, and the filter nowhere worse than
// its measurements (ExpectFilterHelps).
Evaluation ExpectTargetsAtSeed(const std::string& scene, uint32_t seed, double detection,
                               double p95_mm, int swaps) {
  TempDir dir;
  const Evaluation ev = TrackAndScoreRecording(Render(scene, dir, 0, seed), dir, "seed");
  EXPECT_GE(ev.frames_both_tips_detected, detection * ev.frames_both_tips_visible);
  EXPECT_LE(ev.tips_3d_mm.p95, p95_mm);
  EXPECT_LE(ev.identity_swaps, swaps);
  ExpectFilterHelps(ev, scene + " seed " + std::to_string(seed));
  return ev;
}

// Another seed's hard cases: another noise, and the hand first found where
// its shape cannot tell thumb from index (the index pointing at the camera
// beside the curled fingers). Identities taken there give way to the first
// frame that tells them clearly: with them kept until three such frames in a
// row, thumb and index were swapped for the 11 frames after the hand was
// found (a p95 of 32.4 mm and 9 swaps; 17.6 mm and 1 here).
TEST(TrackerAcceptance, HardCasesAnotherSeed) {
  DG_RELEASE_ONLY();
  ExpectTargetsAtSeed("hard-cases", 4, 0.70, 30.0, 1);
}

// Seed 6's pinch: in one frame the index's candidate slips half a finger
// down it, beyond the reach within which last frame's pair is followed. With
// the identities then taken from the shape, which cannot tell them apart in
// this pose (15 mm of margin, 20 needed), thumb and index stayed swapped for
// the 54 frames after (a p95 of 82.8 mm, 58 swaps); the thumb's end, which
// stayed, keeps them (3.2 mm, none). On pinch-fast with seed 13 the slipped
// end, nearer the web, makes the shape say clearly the wrong way round (58 mm
// of margin); believed there, it swapped them (34 swaps, a p95 of 88.3 mm).
// An end without a fingertip's round cap does not count there (none, 3.2 mm).
TEST(TrackerAcceptance, PinchAnotherSeed) {
  DG_RELEASE_ONLY();
  ExpectTargetsAtSeed("pinch", 6, 0.98, 5.0, 1);
  ExpectTargetsAtSeed("pinch-fast", 13, 0.98, 5.0, 1);
}

// Seed 2's hard cases hold the hand still for 55 frames: the filtered thumb's
// jitter there was 0.51 of its measurements' with the steady model's noise
// at 0.0005 m^2/s^3 (0.40 with 0.0001).
TEST(TrackerAcceptance, HardCasesJitterAtRestAnotherSeed) {
  DG_RELEASE_ONLY();
  const Evaluation ev = ExpectTargetsAtSeed("hard-cases", 2, 0.70, 30.0, 1);
  EXPECT_GE(ev.points.at("thumb_tip").rest_frames, 50);
}

// A copy of the fakenect recording `from` in `to` with every device timestamp
// rounded to a multiple of `ticks` (the Kinect's 60 MHz clock): frame steps
// that jitter by up to that much. The files are linked, renamed.
void RoundDeviceClock(const std::filesystem::path& from, const std::filesystem::path& to,
                      int64_t ticks) {
  test::RewriteFakenect(from, to, 1, [&](test::FakenectEntry e, int, const auto&) {
    e.device_ts = (e.device_ts + ticks / 2) / ticks * ticks;
    return e;
  });
}

// The hard cases' p95 is not chaotic: with every frame step rounded to 1 ms
// or to 10 ms (a device clock of coarser resolution), it moves by less than
// 10 % (16.6, 16.5 and 16.6 mm here; 20.3, 20.3 and 20.8 mm before fingertips
// seen end-on).
TEST(TrackerAcceptance, HardCasesStableUnderClockRounding) {
  DG_RELEASE_ONLY();
  TempDir dir;
  const std::filesystem::path exact = Render("hard-cases", dir);
  std::vector<double> p95;
  for (const int64_t ticks : {int64_t{0}, int64_t{60000}, int64_t{600000}}) {
    const std::filesystem::path rec = ticks == 0 ? exact : dir / ("rec-" + std::to_string(ticks));
    if (ticks > 0) RoundDeviceClock(exact, rec, ticks);
    p95.push_back(TrackAndScoreRecording(rec, dir, std::to_string(ticks)).tips_3d_mm.p95);
  }
  for (size_t i = 1; i < p95.size(); ++i)
    EXPECT_NEAR(p95[i], p95[0], 0.1 * p95[0]) << "rounding " << i << ": " << p95[i] << " mm";
  EXPECT_LE(p95[0], 30.0);
}

// Both tips are found in at least 90 % of the frames that show them, in every
// 25 cm band out to 1.5 m (the detector's far limit is 1.6 m).
// Hands that are not ours: 20 random hands (seeds 101-120; the identity was
// tuned on seeds 1-6 only), each as a right and as a left hand, over the
// open-hand scene's first 3 s (0.55-0.75 m, fingers opening and closing).
// Each track names its hand; thumb and index are swapped in at most 1 % of
// the tracked frames over all of them (7 of 2533 here); over the hands, the
// median hand's detection is at least 95 % (100 %), its tips' median error
// within 3 mm (1.9) and their p95 within 15 mm (4.3). The worst hands are
// printed, not held: a hand whose index is much shorter than its middle
// finger, the fingers closed, has its index taken at the middle's end (the
// worst hand's p95 is 145 mm; thumb or index on a wrong finger in 418 frames).
TEST(TrackerAcceptance, RandomHandsOfEitherChirality) {
  DG_RELEASE_ONLY();
  int64_t detected = 0, swaps = 0, wrong = 0;
  std::vector<double> detection, median, p95;
  for (uint64_t seed = 101; seed <= 120; ++seed)
    for (const char* hand : {"right", "left"}) {
      TempDir dir;
      synth::SynthOptions s;
      s.scene = "open-hand";
      s.seed = seed;
      s.random_hand = seed;
      s.hand = hand;
      s.take = 90;
      s.output = dir / "rec";
      synth::RunSynth(s);
      nlohmann::json summary;
      const Evaluation ev = TrackAndScoreRecording(s.output, dir, hand, &summary);
      const std::string tag = "hand " + std::to_string(seed) + " " + hand;
      EXPECT_EQ(summary["hand"], hand) << tag;
      detected += ev.frames_both_tips_detected;
      swaps += ev.identity_swaps;
      wrong += ev.wrong_finger;
      detection.push_back(static_cast<double>(ev.frames_both_tips_detected) /
                          std::max<int64_t>(1, ev.frames_both_tips_visible));
      median.push_back(ev.tips_3d_mm.median);
      p95.push_back(ev.tips_3d_mm.p95);
    }
  const auto mid = [](std::vector<double> v) { return Percentile(std::move(v), 0.5); };
  std::printf(
      "random hands: swaps %lld of %lld tracked frames, thumb or index on a wrong finger in "
      "%lld; detection median %.3f worst %.3f; tips median %.1f mm (worst hand %.1f), p95 "
      "%.1f mm (worst hand %.1f)\n",
      static_cast<long long>(swaps), static_cast<long long>(detected),
      static_cast<long long>(wrong), mid(detection),
      *std::min_element(detection.begin(), detection.end()), mid(median),
      *std::max_element(median.begin(), median.end()), mid(p95),
      *std::max_element(p95.begin(), p95.end()));
  EXPECT_LE(swaps, 0.01 * detected);
  EXPECT_GE(mid(detection), 0.95);
  EXPECT_LE(mid(median), 3.0);
  EXPECT_LE(mid(p95), 15.0);
}

// The track names the hand, whichever way it is held and seen: a right hand
// with its back to the camera is still right; a mirrored image of it (as
// OpenNI records) shows a left hand, unless the tracker is told the images
// are mirrored.
TEST(TrackerAcceptance, TheTrackNamesItsHand) {
  DG_RELEASE_ONLY();
  struct Case {
    const char *hand, *palm;
    bool mirror, told;
    const char* expected;
  };
  for (const Case& c :
       {Case{"right", "away", false, false, "right"}, Case{"left", "away", false, false, "left"},
        Case{"right", "toward", true, false, "left"},
        Case{"right", "toward", true, true, "right"}}) {
    TempDir dir;
    synth::SynthOptions s;
    s.scene = "open-hand";
    s.random_hand = 7;
    s.hand = c.hand;
    s.palm = c.palm;
    s.mirror = c.mirror;
    s.take = 90;
    s.output = dir / "rec";
    synth::RunSynth(s);
    TrackerOptions t;
    t.mirrored = c.told;
    nlohmann::json summary;
    TrackAndScoreRecording(s.output, dir, "t", &summary, t);
    EXPECT_EQ(summary["hand"], c.expected)
        << c.hand << " hand, palm " << c.palm << (c.mirror ? ", mirrored" : "")
        << (c.told ? " (told)" : "");
  }
}

// Real frames of a raised right hand from another structured-light sensor
// (RealSense SR305), labelled by eye (datasets/labels/README.md), never
// tuned on: 10 of the 11 frames are tracked; the index lies within 8 px of its
// label on 8 of them, the thumb within 10 px on 8 (before the identity was
// read from the whole hand: index on 5 of 9 tracked, thumb on 3).
TEST(TrackerAcceptance, RealOpenHandFromAnotherSensor) {
  DG_RELEASE_ONLY();
  DG_REQUIRE_DATASET(frames, "sr305-open-hand");
  TempDir dir;
  TrackOptions t;
  t.input = frames;
  t.calibration = "preset:sr305";
  t.recording.depth_unit_mm = 0.125;
  t.output = dir / "track";
  RunTrack(t);
  EvaluateOptions e;
  e.track = t.output;
  e.labels =
      std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "datasets" / "labels" / "sr305-open-hand.csv";
  e.output = dir / "eval";
  LabelScore score;
  RunEvaluate(e, &score);
  EXPECT_GE(score.hand_frames_tracked, 10);
  std::map<std::string, int> close;
  const CsvTable errors = CsvTable::Read(e.output / "errors.csv");
  for (size_t r = 0; r < errors.rows(); ++r) {
    const std::string point = errors.Text(r, errors.Column("point"));
    const double px = errors.Number(r, errors.Column("error_2d_px"));
    close[point] += px <= (point == "thumb_tip" ? 10.0 : 8.0);
  }
  EXPECT_GE(close["index_tip"], 8);
  EXPECT_GE(close["thumb_tip"], 8);
}

TEST(TrackerAcceptance, DistanceSweep) {
  DG_RELEASE_ONLY();
  TempDir dir;
  const Evaluation ev = TrackAndScore("distance-sweep", dir);
  int bins = 0;
  for (const DetectionBin& b : ev.detection_by_distance) {
    if (b.to_m > 1.5 + 1e-9) continue;
    ++bins;
    EXPECT_GE(b.detected, 0.9 * static_cast<double>(b.visible))
        << b.from_m << "-" << b.to_m << " m";
  }
  EXPECT_EQ(bins, 4);  // 0.5-0.75, ..., 1.25-1.5 m: nearer, the Kinect measures nothing
  // The palm centre's filtered median is 0.04 mm above the measurements'
  // (1.65 against 1.61 mm), within its interval (-0.15..+0.26 mm).
  // With the steady and the manoeuvre model alone it was 0.13 mm above: on
  // the approach, slowing down steadily, the steady model's velocity ran
  // ahead of the hand's.
  ExpectFilterHelps(ev, "distance-sweep");
}

}  // namespace
}  // namespace depthgrasp
