#include "synth/recording.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "core/check.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/media.h"
#include "core/output.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "io/fakenect.h"
#include "io/pgm_source.h"
#include "io/pnm.h"

namespace fs = std::filesystem;

namespace depthgrasp::synth {
namespace {

// A fixed epoch keeps file names, and so the output, identical for one seed.
constexpr double kEpochS = 1700000000.0;

uint64_t FrameSeed(uint64_t seed, int64_t frame) {
  // SplitMix64 of (seed, frame): neighbouring seeds give unrelated streams.
  uint64_t z = seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(frame) + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::string ViewStem(int64_t i) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%04lld", static_cast<long long>(i));
  return buf;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

int PartAt(const DepthRender& r, const Scene& scene, int u, int v) {
  const int s = r.shape(v, u);
  return s < 0 ? -1 : scene.shapes[static_cast<size_t>(s)].part;
}

}  // namespace

DisparityDistortion ParseDistortionSpec(const std::string& spec, const PinholeCamera& depth) {
  const std::string prefix = "herrera:";
  double codes = 0;
  size_t used = 0;
  bool ok = spec.rfind(prefix, 0) == 0;
  if (ok) try {
      codes = std::stod(spec.substr(prefix.size()), &used);
      ok = used == spec.size() - prefix.size() && std::isfinite(codes) && std::abs(codes) <= 50;
    } catch (const std::exception&) {
      ok = false;
    }
  if (!ok)
    throw UsageError(
        "synth: --disparity-distortion " + spec +
        ": expected herrera:CODES (the distortion at the image corners in raw codes at "
        "code 700, |CODES| <= 50)");
  return HerreraLikeDistortion({depth.width, depth.height}, codes);
}

bool SynthOptions::Check(std::string* error) const {
  bool known = scene == "chessboard";
  std::string names;
  for (const auto& n : SequenceNames()) known |= n == scene, names += n + ", ";
  OptionCheck c("synth", error);
  c.That(known, "scene", scene, "unknown (known: " + names + "chessboard)")
      .Ge("frames", frames, static_cast<decltype(frames)>(0))
      .Ge("take", take, static_cast<decltype(take)>(0))
      .Required("output", output.string())
      .Ge("jobs", jobs, 0)
      .That(hand_scale == 0 || (hand_scale >= 0.6 && hand_scale <= 1.5), "hand_scale", hand_scale,
            "must be 0 (the scene's own) or 0.6-1.5")
      .That(hand == "right" || hand == "left", "hand", hand, "expected right or left")
      .That(palm == "toward" || palm == "away", "palm", palm, "expected toward or away")
      .Nested(c.ok() && sensor.Check(error))
      .Nested(c.ok() && (scene != "chessboard" || board.Check(error)));
  return c.ok();
}

nlohmann::json SynthOptions::ToJson() const {
  // The output folder is left out: it is the folder itself, and copies must compare equal.
  nlohmann::json j = {{"scene", scene},   {"seed", seed}, {"hand_scale", hand_scale},
                      {"frames", frames}, {"take", take}, {"calibration", calibration},
                      {"rgb", rgb}};
  j["hand"] = {{"random_seed", random_hand}, {"chirality", hand}, {"palm", palm}};
  j["mirror"] = mirror;
  j["sensor"] = {{"baseline_m", sensor.baseline_m},
                 {"noise", sensor.noise},
                 {"min_range_m", sensor.min_range_m},
                 {"max_range_m", sensor.max_range_m},
                 {"far_dropout_span_m", sensor.far_dropout_span_m},
                 {"grazing_start_deg", sensor.grazing_start_deg},
                 {"grazing_end_deg", sensor.grazing_end_deg},
                 {"lateral_sigma_px", sensor.lateral_sigma_px},
                 {"noise_correlation_px", sensor.noise_correlation_px},
                 {"edge_dilation_px", sensor.edge_dilation_px},
                 {"image_supersampling", sensor.image_supersampling}};
  if (scene == "chessboard")
    j["board"] = {{"cols", board.cols},
                  {"rows", board.rows},
                  {"square_m", board.square_m},
                  {"views", frames > 0 ? static_cast<int>(frames) : board.views},
                  {"min_distance_m", board.min_distance_m},
                  {"max_distance_m", board.max_distance_m},
                  {"max_tilt_deg", board.max_tilt_deg},
                  {"max_roll_deg", board.max_roll_deg},
                  {"wall_views", board.wall_views}};
  if (!disparity_distortion.empty()) j["disparity_distortion"] = disparity_distortion;
  return j;
}

std::string SynthSummary::BriefReport() const {
  char buf[192];
  std::snprintf(buf, sizeof buf,
                "synth %s: %lld frames in %.2f s (%.1f frames/s), no depth %.1f %% of pixels",
                scene.c_str(), static_cast<long long>(frames), seconds,
                seconds > 0 ? frames / seconds : 0.0, 100.0 * invalid_pixel_share);
  return buf;
}

bool PointVisible(const std::string& name, const HandModel& hand, const Scene& scene,
                  const DepthRender& r, const PinholeCamera& cam) {
  const cv::Vec3d p = hand.points.at(name);
  int finger = -1;
  const char* tips[5] = {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"};
  for (int f = 0; f < 5; ++f)
    if (name == tips[f]) finger = f;
  // The surface point the camera would see: one radius towards the camera for a tip.
  const cv::Vec3d s = finger >= 0 ? p - hand.tip_radius_m[finger] * cv::normalize(p) : p;
  if (s[2] <= 0) return false;
  const cv::Point2d px = cam.Project({s[0], s[1], s[2]});
  const int u = static_cast<int>(std::lround(px.x)), v = static_cast<int>(std::lround(px.y));
  if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) return false;
  if (r.raw(v, u) == kRawNoDepth) return false;  // shadowed or dropped out
  const int part = PartAt(r, scene, u, v);
  const float z = r.ideal_z(v, u);
  if (finger >= 0)  // this finger's distal segment, about where its skin should be
    return part == FingerPart(finger, 2) && std::abs(z - s[2]) < hand.tip_radius_m[finger] + 0.004;
  if (name == "palm_center") return part == kPalmPart;
  return (part == kForearmPart || part == kPalmPart) &&
         std::abs(z - s[2]) < 0.012;  // wrist surface points
}

std::string GroundTruthHeader(bool with_object) {
  std::string h = "frame,device_ts,host_s";
  for (const auto& n : HandPointNames())
    h += "," + n + "_x," + n + "_y," + n + "_z," + n + "_visible";
  if (with_object) h += ",object_x,object_y,object_z";
  return h + "\n";
}

std::string GroundTruthRow(int64_t frame, uint32_t device_ts, double host_s, const SequenceFrame& f,
                           const DepthRender& r, const Calibration& calib, bool with_object) {
  std::string row = std::to_string(frame) + "," + std::to_string(device_ts) + "," + Fmt(host_s);
  for (const auto& n : HandPointNames()) {
    if (!f.hand) {
      row += ",,,,0";
      continue;
    }
    const cv::Vec3d p = f.hand->points.at(n);
    row += "," + Fmt(p[0]) + "," + Fmt(p[1]) + "," + Fmt(p[2]) + "," +
           (PointVisible(n, *f.hand, f.scene, r, calib.depth_camera) ? "1" : "0");
  }
  if (with_object) {
    if (f.object_centre_m) {
      const cv::Vec3d o = *f.object_centre_m;
      row += "," + Fmt(o[0]) + "," + Fmt(o[1]) + "," + Fmt(o[2]);
    } else {
      row += ",,,";
    }
  }
  return row + "\n";
}

std::string PenTruthHeader() { return "frame,device_ts,stroke,x_m,y_m,z_m,u,v\n"; }

std::string PenTruthRow(int64_t frame, uint32_t device_ts, const SequenceFrame& f,
                        const Calibration& calibration) {
  std::string row = std::to_string(frame) + "," + std::to_string(device_ts) + ",";
  if (!f.pen) return row + ",,,,,\n";
  const cv::Vec3d p = f.pen->point_m;
  const cv::Point2d px = calibration.depth_camera.Project({p[0], p[1], p[2]});
  return row + std::to_string(f.pen->stroke) + "," + Fmt(p[0]) + "," + Fmt(p[1]) + "," + Fmt(p[2]) +
         "," + Fmt(px.x) + "," + Fmt(px.y) + "\n";
}

HandChoice HandChoiceOf(const SynthOptions& o) {
  HandChoice h;
  h.scale = o.hand_scale;
  h.random_seed = o.random_hand;
  h.left = o.hand == "left";
  h.turned = o.palm == "away";
  return h;
}

void MirrorFrame(const PinholeCamera& cam, SequenceFrame* f, DepthRender* r, cv::Mat3b* rgb) {
  for (cv::Mat* m : {static_cast<cv::Mat*>(&r->raw), static_cast<cv::Mat*>(&r->ideal_z),
                     static_cast<cv::Mat*>(&r->shadow), static_cast<cv::Mat*>(&r->shape)})
    if (!m->empty()) cv::flip(*m, *m, 1);
  if (rgb && !rgb->empty()) cv::flip(*rgb, *rgb, 1);
  // The point seen at (width - 1 - u, v), at the same depth.
  const auto mirror = [&cam](cv::Vec3d* p) {
    const double z = (*p)[2];
    if (!(z > 0)) return;
    const cv::Point2d px = cam.Project({(*p)[0], (*p)[1], z});
    const cv::Point2d ray = cam.Unproject({cam.width - 1 - px.x, px.y});
    *p = {ray.x * z, ray.y * z, z};
  };
  if (f->hand) {
    for (auto& [name, p] : f->hand->points) mirror(&p);
    for (auto& finger : f->hand->joints)
      for (cv::Vec3d& p : finger) mirror(&p);
  }
  if (f->object_centre_m) mirror(&*f->object_centre_m);
  if (f->pen) mirror(&f->pen->point_m);
}

namespace {

struct RenderedFrame {
  RawFrame frame;
  std::string gt_row, pen_row;
  double invalid_share = 0;
};

SynthSummary WriteSequence(const SynthOptions& o, const Calibration& calib, const fs::path& dir) {
  const auto seq = MakeSequence(o.scene, o.seed, HandChoiceOf(o));
  // `n` frames make the scene's timing; the first `m` of them are written.
  const int64_t n = o.frames > 0 ? o.frames : seq->NaturalFrames();
  const int64_t m = o.take > 0 ? std::min(o.take, n) : n;
  const KinectSensor sensor(calib, o.sensor);
  FakenectWriter writer(dir);
  std::ofstream gt, pen;
  if (o.scene != "planes") {
    gt.open(dir / "groundtruth.csv");
    gt << GroundTruthHeader(seq->HasObject());
  }
  if (seq->HasPen()) {
    pen.open(dir / "pen-truth.csv");
    pen << PenTruthHeader();
  }
  SynthSummary summary;
  summary.scene = o.scene;
  Progress progress("synth " + o.scene, m);
  double invalid = 0;
  const int64_t chunk = 16;
  for (int64_t start = 0; start < m; start += chunk) {
    const int64_t count = std::min(chunk, m - start);
    std::vector<RenderedFrame> out(static_cast<size_t>(count));
    ParallelFor(count, o.jobs, [&](int64_t k) {
      ThrowIfInterrupted();
      const int64_t i = start + k;
      SequenceFrame sf = seq->Frame(i, n);
      const uint64_t fs = FrameSeed(o.seed, i);
      DepthRender dr = sensor.RenderDepth(sf.scene, fs);
      RenderedFrame& rf = out[static_cast<size_t>(k)];
      rf.frame.index = i;
      SynthesiseTimestamps(i, 30.0, &rf.frame);
      rf.frame.host_s += kEpochS;
      if (o.rgb && calib.rgb_camera) rf.frame.rgb = sensor.RenderRgb(sf.scene, fs ^ 0x5bd1e995ULL);
      if (o.mirror) MirrorFrame(calib.depth_camera, &sf, &dr, &rf.frame.rgb);
      rf.frame.depth = dr.raw;
      AccelSample a;
      a.y = 819;  // level sensor: 1 g along +y
      a.host_s = rf.frame.host_s - 0.002;
      rf.frame.accel = a;
      rf.invalid_share = static_cast<double>(cv::countNonZero(dr.raw == kRawNoDepth)) /
                         static_cast<double>(dr.raw.total());
      if (gt.is_open())
        rf.gt_row =
            GroundTruthRow(i, rf.frame.device_ts, rf.frame.host_s, sf, dr, calib, seq->HasObject());
      if (pen.is_open()) rf.pen_row = PenTruthRow(i, rf.frame.device_ts, sf, calib);
      progress.Advance();
    });
    for (const RenderedFrame& rf : out) {
      writer.AddFrame(rf.frame);
      if (gt.is_open()) gt << rf.gt_row;
      if (pen.is_open()) pen << rf.pen_row;
      invalid += rf.invalid_share;
    }
  }
  progress.Finish();
  writer.Close();
  for (auto [file, name] : {std::pair{&gt, "groundtruth.csv"}, std::pair{&pen, "pen-truth.csv"}}) {
    if (!file->is_open()) continue;
    file->close();
    if (!*file) throw IoError((dir / name).string() + ": write failed");
  }
  if (const auto labels = seq->GestureLabels(n); !labels.empty()) {
    std::ofstream g(dir / "gestures.csv");
    g << "start_frame,end_frame,command\n";
    for (const GestureLabel& l : labels)
      if (l.end_frame < m) g << l.start_frame << "," << l.end_frame << "," << l.command << "\n";
    if (!g) throw IoError((dir / "gestures.csv").string() + ": write failed");
  }
  summary.frames = m;
  summary.invalid_pixel_share = invalid / static_cast<double>(m);
  return summary;
}

SynthSummary WriteChessboards(const SynthOptions& o, const Calibration& calib,
                              const fs::path& dir) {
  ChessboardOptions board = o.board;
  if (o.frames > 0) board.views = static_cast<int>(o.frames);
  const KinectSensor sensor(calib, o.sensor);
  const std::vector<BoardPose> poses = ChessboardPoses(board, calib, o.seed);
  if (static_cast<int>(poses.size()) < board.views)
    throw UsageError(
        "chessboard: only " + std::to_string(poses.size()) + " of " + std::to_string(board.views) +
        " board poses fit in both cameras; use a smaller board or a shorter distance range");
  Progress progress("synth chessboard", board.views);
  std::vector<double> invalid(static_cast<size_t>(board.views), 0.0);
  ParallelFor(board.views, o.jobs, [&](int64_t i) {
    ThrowIfInterrupted();
    const Scene scene = ChessboardScene(board, poses[static_cast<size_t>(i)]);
    const uint64_t fs = FrameSeed(o.seed, i);
    const std::string stem = ViewStem(i);
    const DepthRender dr = sensor.RenderDepth(scene, fs);
    WriteDepthPgm(dir / (stem + "-d.pgm"), dr.raw, ByteOrder::kBig, 2048);
    const cv::Mat1b ir = sensor.RenderIr(scene, fs ^ 0x9e3779b9ULL);
    if (!media::WriteImage(dir / (stem + "-ir.png"), ir)) throw IoError("cannot write IR image");
    if (calib.rgb_camera) {
      cv::Mat3b rgb = sensor.RenderRgb(scene, fs ^ 0x5bd1e995ULL), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      if (!media::WriteImage(dir / (stem + "-c1.png"), bgr))
        throw IoError("cannot write RGB image");
    }
    invalid[static_cast<size_t>(i)] = static_cast<double>(cv::countNonZero(dr.raw == kRawNoDepth)) /
                                      static_cast<double>(dr.raw.total());
    progress.Advance();
  });
  progress.Finish();
  // Depth-only wall views, numbered after the board views.
  const auto walls = WallPoses(board, o.seed);
  ParallelFor(static_cast<int64_t>(walls.size()), o.jobs, [&](int64_t k) {
    ThrowIfInterrupted();
    const auto& [dist, normal] = walls[static_cast<size_t>(k)];
    const DepthRender dr =
        sensor.RenderDepth(WallScene(dist, normal), FrameSeed(o.seed, board.views + k));
    WriteDepthPgm(dir / (ViewStem(board.views + k) + "-d.pgm"), dr.raw, ByteOrder::kBig, 2048);
  });
  // Truth: the board and every view's pose (depth_from_board).
  {
    const fs::path tmp = dir / "truth.yaml.tmp.yaml";
    cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
    fs << "board"
       << "{"
       << "cols" << board.cols << "rows" << board.rows << "square_m" << board.square_m << "}";
    fs << "views"
       << "[";
    for (size_t i = 0; i < poses.size(); ++i) {
      fs << "{"
         << "name" << ViewStem(static_cast<int64_t>(i)) << "depth_from_board_R"
         << cv::Mat(poses[i].R) << "depth_from_board_t_m" << cv::Mat(poses[i].t) << "}";
    }
    fs << "]";
    fs.release();
    fs::rename(tmp, dir / "truth.yaml");
  }
  SynthSummary summary;
  summary.scene = "chessboard";
  summary.frames = board.views;
  double sum = 0;
  for (double v : invalid) sum += v;
  summary.invalid_pixel_share = sum / board.views;
  return summary;
}

}  // namespace

SynthSummary RunSynth(const SynthOptions& options) {
  // No wall-clock fields: the same seed must give byte-identical folders.
  CommandOutput out("synth", options, {"synth.json", /*timestamped=*/false});
  Calibration calib = LoadCalibration(options.calibration);
  if (!options.disparity_distortion.empty())
    calib.disparity_distortion = std::make_shared<DisparityDistortion>(
        ParseDistortionSpec(options.disparity_distortion, calib.depth_camera));
  SynthSummary summary = options.scene == "chessboard" ? WriteChessboards(options, calib, out.dir())
                                                       : WriteSequence(options, calib, out.dir());
  WriteCalibration(out.dir() / "calibration.yaml", calib);
  summary.seconds = out.seconds();
  std::string description = "chessboard capture set";
  nlohmann::json facts = nlohmann::json::object();
  if (options.scene != "chessboard") {
    const auto seq = MakeSequence(options.scene, options.seed, HandChoiceOf(options));
    description = seq->Description();
    facts = seq->Facts();
  }
  nlohmann::json sections = {{"description", description},
                             {"frames", summary.frames},
                             {"invalid_pixel_share", summary.invalid_pixel_share}};
  if (!facts.empty()) sections["scene_facts"] = facts;
  out.Commit(sections);
  return summary;
}

}  // namespace depthgrasp::synth
