// 2D pixel labels: read with their errors, and a track scored against labels
// made from the synthetic ground truth, which evaluate also scores in 3D.
#include "tracking/labels.h"

#include <fstream>
#include <tuple>

#include "camera/back_projector.h"
#include "camera/calibration.h"
#include "core/error.h"
#include "io/open_recording.h"
#include "pipeline/track.h"
#include "synth/recording.h"
#include "synth_track.h"
#include "test_util.h"
#include "tracking/hand_detector.h"

namespace depthgrasp {
namespace {

using test::ExpectThrowWith;
using test::TempDir;

void WriteText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

TEST(Labels, ReadAndRefuseNamingTheLine) {
  TempDir dir;
  WriteText(dir / "ok.csv",
            "frame,point,u,v\n3,none,,\n5,index_tip,10.5,20\n5,palm_center,30,40\n");
  const PixelLabels l = PixelLabels::Read(dir / "ok.csv");
  ASSERT_EQ(l.frames.size(), 2u);
  EXPECT_TRUE(l.frames.at(3).empty());
  EXPECT_EQ(l.frames.at(5).at("index_tip"), cv::Point2d(10.5, 20));
  WriteText(dir / "name.csv", "frame,point,u,v\n1,knuckle,1,2\n");
  ExpectThrowWith<DataError>([&] { PixelLabels::Read(dir / "name.csv"); },
                             {"name.csv", "line 2", "knuckle", "thumb_tip"});
  WriteText(dir / "both.csv", "frame,point,u,v\n1,thumb_tip,1,2\n1,none,,\n");
  ExpectThrowWith<DataError>([&] { PixelLabels::Read(dir / "both.csv"); },
                             {"both.csv", "line 3", "none"});
  WriteText(dir / "twice.csv", "frame,point,u,v\n1,thumb_tip,1,2\n1,thumb_tip,3,4\n");
  ExpectThrowWith<DataError>([&] { PixelLabels::Read(dir / "twice.csv"); },
                             {"twice.csv", "line 3", "twice"});
  WriteText(dir / "uv.csv", "frame,point,u,v\n1,thumb_tip,,4\n");
  ExpectThrowWith<DataError>([&] { PixelLabels::Read(dir / "uv.csv"); }, {"uv.csv", "line 2"});
}

TEST(Labels, DepthNearPixelTakesTheFrontSurface) {
  cv::Mat1f z(10, 10, 2.0f);
  z(5, 5) = std::numeric_limits<float>::quiet_NaN();
  for (int v = 3; v <= 7; ++v) z(v, 3) = z(v, 4) = 0.5f;  // an edge: the hand in front
  EXPECT_FLOAT_EQ(DepthNearPixel(z, {5, 5}), 0.5f);       // 10 of 24 valid are the hand
  EXPECT_FLOAT_EQ(DepthNearPixel(z, {8.4, 8.4}), 2.0f);
  cv::Mat1f none(4, 4, std::numeric_limits<float>::quiet_NaN());
  EXPECT_TRUE(std::isnan(DepthNearPixel(none, {1, 1})));
}

// Labels are the true points projected to pixels (every third frame), and five
// frames are labelled without a hand though one is there: the pixel error is
// the 2D error of the 3D evaluation, the 3D error through the depth at the
// labels is close to the true 3D error, and the five are false hands.
TEST(Labels, ScoreAgreesWithTheGroundTruthOnASyntheticHand) {
  TempDir dir;
  synth::SynthOptions s;
  s.scene = "open-hand";
  s.take = 90;
  const TrackOptions t = test::SynthAndTrack(s, dir.path());
  const Calibration calib = ReadCalibration(t.output / "calibration.yaml");
  const CsvTable gt = CsvTable::Read(t.input / "groundtruth.csv");
  std::ofstream labels(dir / "labels.csv");
  labels << "frame,point,u,v\n";
  labels.precision(10);
  int labelled = 0;
  for (size_t r = 0; r < gt.rows(); r += 3) {
    const int64_t frame = gt.Integer(r, gt.Column("frame"), 0, kMaxFrame);
    if (r >= 75) {  // the last five labelled frames: "no hand"
      labels << frame << ",none,,\n";
      continue;
    }
    for (const char* name : {"thumb_tip", "index_tip", "palm_center"}) {
      const auto p = gt.Point3(r, name);
      if (!p || gt.Number(r, gt.Column(std::string(name) + "_visible")) != 1.0) continue;
      const cv::Point2d px = calib.depth_camera.Project({(*p)[0], (*p)[1], (*p)[2]});
      labels << frame << "," << name << "," << px.x << "," << px.y << "\n";
      labelled += name == std::string("index_tip");
    }
  }
  labels.close();
  ASSERT_GE(labelled, 20);

  EvaluateOptions e3;
  e3.track = t.output;
  e3.groundtruth = t.input / "groundtruth.csv";
  e3.output = dir / "eval-3d";
  const Evaluation truth = RunEvaluate(e3);
  EvaluateOptions e2;
  e2.track = t.output;
  e2.labels = dir / "labels.csv";
  e2.output = dir / "eval-labels";
  LabelScore score;
  const Evaluation through_depth = RunEvaluate(e2, &score);

  EXPECT_EQ(score.none_frames, 5);
  EXPECT_EQ(score.false_hands, 5);
  EXPECT_EQ(score.hand_frames, 25);
  // The sequence starts with the hand at its nearest (the thumb at 0.50 m),
  // where the tracker finds it from the fifth frame on: two labelled frames
  // may be missed.
  EXPECT_GE(score.hand_frames_tracked, 23);
  for (const char* name : {"thumb_tip", "index_tip"}) {
    const LabelPointScore& p = score.points.at(name);
    EXPECT_GE(p.reported, p.labelled - 2) << name;
    // The tracker's pixel against the projected truth: the evaluation's 2D
    // error over all frames, sampled every third.
    EXPECT_NEAR(p.error_px.median, truth.points.at(name).error_2d_px.median, 1.0) << name;
    EXPECT_LT(p.error_px.median, 3.0) << name;
    // In 3D through the depth at the labelled pixel: the fingertip's skin,
    // which the tracker's tip is a finger's radius behind (as the truth's is):
    // the error grows by up to that radius, and no more.
    EXPECT_EQ(p.with_depth, p.labelled) << name;
    const double radius_mm =
        1e3 * (name == std::string("thumb_tip") ? HandDetectorOptions().fingertips.thumb_radius_m
                                                : HandDetectorOptions().fingertips.finger_radius_m);
    EXPECT_GE(through_depth.points.at(name).error_3d_mm.median,
              truth.points.at(name).error_3d_mm.median - 1.0)
        << name;
    EXPECT_LE(through_depth.points.at(name).error_3d_mm.median,
              truth.points.at(name).error_3d_mm.median + radius_mm + 1.0)
        << name;
  }
  std::ifstream in(dir / "eval-labels" / "evaluation.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["labels"]["false_hands"], 5);
  EXPECT_EQ(j["options"]["labels"], (dir / "labels.csv").string());

  EvaluateOptions bad = e2;
  bad.groundtruth = e3.groundtruth;
  bad.output = dir / "eval-bad";
  ExpectThrowWith<UsageError>([&] { RunEvaluate(bad); }, {"groundtruth", "labels"});
}

// The real office recordings, their frames labelled by hand as showing no hand
// (datasets/labels/README.md): none is reported as a hand, with the
// detector's range (the walls are 1.8-2.9 m away, beyond it) and with the
// range opened to 3.5 m, where the hand check itself must say no.
TEST(Labels, NoHandOnTheLabelledRealOfficeFrames) {
  DG_RELEASE_ONLY();
  for (const auto& [name, frames] : std::vector<std::pair<std::string, int>>{
           {"fakenect-office-planes", 36}, {"fakenect-office-short", 4}}) {
    DG_REQUIRE_DATASET(rec, name);
    for (const double far_m : {1.6, 3.5}) {
      TempDir dir;
      TrackOptions t;
      t.input = rec;
      t.calibration = "preset:paper";
      t.output = dir / "track";
      t.tracker.detector.segment.far_m = far_m;
      RunTrack(t);
      EvaluateOptions e;
      e.track = t.output;
      e.labels =
          std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "datasets" / "labels" / (name + ".csv");
      e.output = dir / "eval";
      LabelScore score;
      RunEvaluate(e, &score);
      EXPECT_EQ(score.none_frames, frames) << name;
      EXPECT_EQ(score.hand_frames, 0) << name;
      EXPECT_EQ(score.false_hands, 0) << name << " far " << far_m << " m";
    }
  }
}

// The real table recording with the background learned from its first 10
// frames: what moves is the two people at the table, one of whose hands lies
// on it. Their heads, shoulders and arms moved only partly; each moved part is
// a piece of a larger surface the background holds at its depth, and none
// is a hand (a head and an arm were, before the foreground's ends were told
// from a hand's: 2 frames with preset:paper, 9 with rgbdemo.yaml).
TEST(Labels, NoHandAmongThePeopleMovingAtTheRealTable) {
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  for (const std::string& calibration :
       {std::string("preset:paper"),
        (std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "calibration" / "rgbdemo.yaml").string()}) {
    TempDir dir;
    TrackOptions t;
    t.input = rec;
    t.calibration = calibration;
    t.output = dir / "track";
    t.tracker.background.frames = 10;
    const TrackSummary s = RunTrack(t);
    EXPECT_EQ(s.frames, 96);
    EXPECT_EQ(s.status_counts.count("tracked"), 0u) << calibration;
    EXPECT_GT(s.rejected_counts.count("a surface the background cuts"), 0u);
    // Nothing the detector takes for a hand while the background learns.
    EXPECT_EQ(s.rejected_counts.at(kLearning), 10);
    EXPECT_TRUE(s.Warnings().empty()) << s.Warnings()[0];
  }
}

// The fist held 0.7 m from the sensor at the real table, its palm centre labelled on
// every frame from the recording's RGB (datasets/labels/README.md): each
// label lies on the fist's depth, and the tracker, whose search ends at the
// thigh in front of it, reports it in none (docs/track-and-evaluate.md's figure).
TEST(Labels, TheFistAtTheRealTable) {
  DG_REQUIRE_DATASET(rec, "fakenect-table-hands");
  const std::filesystem::path labels_csv = std::filesystem::path(DEPTHGRASP_SOURCE_DIR) /
                                           "datasets" / "labels" / "fakenect-table-hands-fist.csv";
  const PixelLabels labels = PixelLabels::Read(labels_csv);
  // The fist's front through each calibration's depth model (m).
  for (const auto& [calibration, near_m, far_m] :
       std::vector<std::tuple<std::string, double, double>>{
           {"preset:paper", 0.655, 0.675},
           {(std::filesystem::path(DEPTHGRASP_SOURCE_DIR) / "calibration" / "rgbdemo.yaml")
                .string(),
            0.685, 0.715}}) {
    TempDir dir;
    TrackOptions t;
    t.input = rec;
    t.calibration = calibration;
    t.output = dir / "track";
    RunTrack(t);
    EvaluateOptions e;
    e.track = t.output;
    e.labels = labels_csv;
    e.output = dir / "eval";
    LabelScore score;
    RunEvaluate(e, &score);
    EXPECT_EQ(score.hand_frames, 96);
    EXPECT_EQ(score.none_frames, 0);
    const LabelPointScore& palm = score.points.at("palm_center");
    EXPECT_EQ(palm.labelled, 96);
    EXPECT_EQ(palm.with_depth, 96);
    EXPECT_EQ(score.hand_frames_tracked, 0) << calibration;
    // Each label on the fist's front.
    const Calibration calib = ReadCalibration(t.output / "calibration.yaml");
    const DepthTable table = MakeDepthTable(calib);
    const std::unique_ptr<FrameSource> source = OpenRecording(rec, RecordingOptions());
    for (const auto& [frame, points] : labels.frames) {
      cv::Mat1f z;
      BackProjector::FrameToDepth(source->Read(frame), table, &z);
      const double d = DepthNearPixel(z, points.at("palm_center"));
      EXPECT_GT(d, near_m) << calibration << " frame " << frame;
      EXPECT_LT(d, far_m) << calibration << " frame " << frame;
    }
  }
}

}  // namespace
}  // namespace depthgrasp
