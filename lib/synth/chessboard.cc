#include "synth/chessboard.h"

#include <cmath>
#include <random>

#include "core/check.h"

namespace depthgrasp::synth {

bool ChessboardOptions::Check(std::string* error) const {
  return OptionCheck("board", error)
      .That(cols >= 2 && rows >= 2, "size", std::to_string(cols) + "x" + std::to_string(rows),
            "needs at least 2x2 inner corners")
      .Gt("square_m", square_m, 0.0)
      .Ge("views", views, 1)
      .Ge("wall_views", wall_views, 0)
      .Gt("min_distance_m", min_distance_m, 0.0)
      .That(max_distance_m > min_distance_m, "max_distance_m", max_distance_m,
            "must be > min_distance_m")
      .That(max_tilt_deg >= 0 && max_tilt_deg < 70, "max_tilt_deg", max_tilt_deg,
            "must be in [0, 70)")
      .ok();
}

Scene ChessboardScene(const ChessboardOptions& o, const BoardPose& pose) {
  Scene scene;
  BoardTexture board;
  board.cols = o.cols;
  board.rows = o.rows;
  board.square_m = o.square_m;
  // The quad is centred on the board; its local origin is the panel centre.
  const double bw = (o.cols + 1) * o.square_m, bh = (o.rows + 1) * o.square_m;
  board.origin_x = -0.5 * (o.cols - 1) * o.square_m;
  board.origin_y = -0.5 * (o.rows - 1) * o.square_m;
  scene.boards.push_back(board);
  const cv::Vec3d centre = pose.t + pose.R * cv::Vec3d(0.5 * (o.cols - 1) * o.square_m,
                                                       0.5 * (o.rows - 1) * o.square_m, 0);
  Shape panel =
      Shape::Quad(centre, pose.R, 0.5 * bw + o.panel_margin_m, 0.5 * bh + o.panel_margin_m);
  panel.material.albedo = 0.55f;
  panel.material.rgb = {140, 140, 140};
  panel.material.board = 0;
  panel.part = 200;
  scene.shapes.push_back(panel);
  Shape wall = Shape::Plane({0, 0, 3.2}, {0, 0, -1});
  wall.material.albedo = 0.3f;
  wall.material.rgb = {90, 100, 110};
  wall.part = 100;
  scene.shapes.push_back(wall);
  return scene;
}

Scene WallScene(double distance_m, const cv::Vec3d& normal) {
  Scene scene;
  Shape wall = Shape::Plane({0, 0, distance_m}, normal);
  wall.material.albedo = 0.5f;
  wall.material.rgb = {150, 150, 150};
  wall.part = 100;
  scene.shapes.push_back(wall);
  return scene;
}

std::vector<std::pair<double, cv::Vec3d>> WallPoses(const ChessboardOptions& o, uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x77a11ULL);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<std::pair<double, cv::Vec3d>> out;
  const double deg = M_PI / 180.0;
  for (int i = 0; i < o.wall_views; ++i) {
    const double k = (i + u01(rng)) / o.wall_views;
    const double dist = o.min_distance_m + (o.max_distance_m - o.min_distance_m) * k;
    const cv::Vec3d n =
        RotY((u01(rng) * 30 - 15) * deg) * RotX((u01(rng) * 30 - 15) * deg) * cv::Vec3d(0, 0, -1);
    out.emplace_back(dist, n);
  }
  return out;
}

std::vector<BoardPose> ChessboardPoses(const ChessboardOptions& o, const Calibration& calib,
                                       uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uni = [&](double a, double b) { return a + (b - a) * u01(rng); };
  const double deg = M_PI / 180.0;
  std::vector<BoardPose> poses;
  for (int attempt = 0; static_cast<int>(poses.size()) < o.views && attempt < 100000; ++attempt) {
    // Spread distances evenly over the views, jittered.
    const double k = (poses.size() + u01(rng)) / o.views;
    const double dist = o.min_distance_m + (o.max_distance_m - o.min_distance_m) * k;
    const cv::Matx33d R = RotY(uni(-o.max_tilt_deg, o.max_tilt_deg) * deg) *
                          RotX(uni(-o.max_tilt_deg, o.max_tilt_deg) * deg) *
                          RotZ(uni(-o.max_roll_deg, o.max_roll_deg) * deg);
    // Board centre somewhere in the central part of the view.
    const cv::Vec3d centre(uni(-0.25, 0.25) * dist, uni(-0.18, 0.18) * dist, dist);
    const cv::Vec3d t =
        centre - R * cv::Vec3d(0.5 * (o.cols - 1) * o.square_m, 0.5 * (o.rows - 1) * o.square_m, 0);
    // Facing the camera (never seen edge-on from behind).
    if ((R * cv::Vec3d(0, 0, 1)).dot(cv::normalize(centre)) < std::cos(60 * deg)) continue;
    bool inside = true;
    // The whole board including its outer squares, in both cameras, 15 px from the edges.
    for (double bx : {-1.0, static_cast<double>(o.cols)})
      for (double by : {-1.0, static_cast<double>(o.rows)}) {
        const cv::Vec3d p = t + R * cv::Vec3d(bx * o.square_m, by * o.square_m, 0);
        const cv::Point2d d = calib.depth_camera.Project({p[0], p[1], p[2]});
        inside &= d.x > 15 && d.y > 15 && d.x < calib.depth_camera.width - 15 &&
                  d.y < calib.depth_camera.height - 15;
        if (calib.rgb_camera) {
          const cv::Vec3d q = calib.depth_from_rgb.Inverse() * p;
          const cv::Point2d c = calib.rgb_camera->Project({q[0], q[1], q[2]});
          inside &= c.x > 15 && c.y > 15 && c.x < calib.rgb_camera->width - 15 &&
                    c.y < calib.rgb_camera->height - 15;
        }
      }
    if (!inside) continue;
    poses.push_back({R, t});
  }
  return poses;
}

}  // namespace depthgrasp::synth
