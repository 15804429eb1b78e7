#include "tracking/labels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <vector>

#include "core/error.h"
#include "core/stats.h"
#include "tracking/observation.h"
#include "tracking/session.h"

namespace depthgrasp {
namespace {

// "thumb_tip, index_tip, ... or wrist_ulnar", for the error naming a bad point.
std::string PointNameList() {
  const auto& names = HandPointNames();
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return out;
}

}  // namespace

PixelLabels PixelLabels::Read(const std::filesystem::path& path) {
  const CsvTable t = CsvTable::Read(path);
  const int fc = t.Column("frame"), pc = t.Column("point"), uc = t.Column("u"), vc = t.Column("v");
  PixelLabels labels;
  std::set<int64_t> none;
  for (size_t r = 0; r < t.rows(); ++r) {
    const int64_t frame = t.Integer(r, fc, 0, kMaxFrame);
    const std::string& point = t.Text(r, pc);
    const std::string line = "line " + std::to_string(r + 2) + ": ";
    auto& points = labels.frames[frame];
    if (point == "none") {
      if (!points.empty() || !none.insert(frame).second)
        throw DataError({path.string()}, line + "frame " + std::to_string(frame) +
                                             " is labelled 'none' and also has points");
      continue;
    }
    if (std::find(HandPointNames().begin(), HandPointNames().end(), point) ==
        HandPointNames().end())
      throw DataError({path.string()},
                      line + "point '" + point + "': expected none, " + PointNameList());
    if (none.count(frame))
      throw DataError({path.string()}, line + "frame " + std::to_string(frame) +
                                           " is labelled 'none' and also has points");
    const double u = t.Finite(r, uc), v = t.Finite(r, vc);
    if (!points.emplace(point, cv::Point2d(u, v)).second)
      throw DataError({path.string()},
                      line + point + " of frame " + std::to_string(frame) + " is labelled twice");
  }
  return labels;
}

double DepthNearPixel(const cv::Mat1f& depth_m, cv::Point2d pixel) {
  const int u0 = static_cast<int>(std::lround(pixel.x)),
            v0 = static_cast<int>(std::lround(pixel.y));
  std::vector<double> z;
  for (int v = std::max(0, v0 - 2); v <= std::min(depth_m.rows - 1, v0 + 2); ++v)
    for (int u = std::max(0, u0 - 2); u <= std::min(depth_m.cols - 1, u0 + 2); ++u)
      if (std::isfinite(depth_m(v, u)) && depth_m(v, u) > 0) z.push_back(depth_m(v, u));
  if (z.empty()) return std::nan("");
  return Percentiles(z, {0.25})[0];
}

LabelScore ScoreLabels(const CsvTable& track, const PixelLabels& labels,
                       const PinholeCamera& camera,
                       const std::function<cv::Mat1f(int64_t frame)>& depth_at,
                       std::string* groundtruth_csv) {
  const int fc = track.Column("frame");
  std::map<int64_t, size_t> row_of;
  for (size_t r = 0; r < track.rows(); ++r) row_of[track.Integer(r, fc, 0, kMaxFrame)] = r;
  LabelScore score;
  // Per track row, the labelled points in 3D (or none).
  std::vector<std::map<std::string, cv::Point3d>> truth(track.rows());
  for (const auto& [frame, points] : labels.frames) {
    const auto it = row_of.find(frame);
    if (it == row_of.end())
      throw DataError({track.path()},
                      "frame " + std::to_string(frame) + " is labelled but not in the track");
    const size_t r = it->second;
    const bool tracked = TrackCsvStatus(track, r) == TrackStatus::kTracked;
    if (points.empty()) {
      ++score.none_frames;
      score.false_hands += tracked ? 1 : 0;
      continue;
    }
    ++score.hand_frames;
    score.hand_frames_tracked += tracked ? 1 : 0;
    const cv::Mat1f depth = depth_at(frame);
    for (const auto& [name, px] : points) {
      LabelPointScore& ps = score.points[name];
      ++ps.labelled;
      const double z = DepthNearPixel(depth, px);
      if (std::isfinite(z)) {
        ++ps.with_depth;
        const cv::Point2d n = camera.Unproject(px);
        truth[r][name] = {n.x * z, n.y * z, z};
      }
    }
  }
  // Pixel errors where the track reported the point in a tracked frame.
  for (auto& [name, ps] : score.points) {
    if (!track.Has(name + "_u")) continue;
    const int uc = track.Column(name + "_u"), vc = track.Column(name + "_v");
    std::vector<double> err;
    for (const auto& [frame, points] : labels.frames) {
      const auto p = points.find(name);
      if (p == points.end()) continue;
      const size_t r = row_of.at(frame);
      const double u = track.Number(r, uc), v = track.Number(r, vc);
      if (TrackCsvStatus(track, r) != TrackStatus::kTracked || !std::isfinite(u) ||
          !std::isfinite(v))
        continue;
      ++ps.reported;
      err.push_back(std::hypot(u - p->second.x, v - p->second.y));
    }
    ps.error_px = ErrorStats::Of(err);
  }
  std::ostringstream csv;
  csv.precision(9);
  csv << "frame";
  for (const auto& name : HandPointNames())
    csv << "," << name << "_x," << name << "_y," << name << "_z," << name << "_visible";
  csv << "\n";
  for (size_t r = 0; r < track.rows(); ++r) {
    csv << track.Text(r, fc);
    for (const auto& name : HandPointNames()) {
      const auto p = truth[r].find(name);
      if (p == truth[r].end()) {
        csv << ",,,,0";
      } else {
        csv << "," << p->second.x << "," << p->second.y << "," << p->second.z << ",1";
      }
    }
    csv << "\n";
  }
  *groundtruth_csv = csv.str();
  return score;
}

nlohmann::json LabelScore::ToJson() const {
  nlohmann::json pts = nlohmann::json::object();
  for (const auto& [name, p] : points)
    pts[name] = {{"labelled", p.labelled},
                 {"with_depth", p.with_depth},
                 {"reported", p.reported},
                 {"error_px", p.error_px.ToJson()}};
  return {{"hand_frames", hand_frames},
          {"hand_frames_tracked", hand_frames_tracked},
          {"detection", hand_frames ? static_cast<double>(hand_frames_tracked) / hand_frames : 0.0},
          {"none_frames", none_frames},
          {"false_hands", false_hands},
          {"points", pts}};
}

std::string LabelScore::BriefReport() const {
  std::string out = "labels: hand tracked in " + std::to_string(hand_frames_tracked) + " of " +
                    std::to_string(hand_frames) + " frames with a hand; false hands in " +
                    std::to_string(false_hands) + " of " + std::to_string(none_frames) +
                    " frames without";
  for (const auto& [name, p] : points) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "; %s %.1f px median (%lld of %lld)", name.c_str(),
                  p.error_px.median, static_cast<long long>(p.reported),
                  static_cast<long long>(p.labelled));
    out += buf;
  }
  return out;
}

}  // namespace depthgrasp
