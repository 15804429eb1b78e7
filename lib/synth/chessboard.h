// Chessboard capture sets for calibration: a printed board on a larger flat
// panel in varied poses at 0.5-2 m. Each view has the IR image (projector
// blocked; corners visible), the raw depth of the panel and the RGB image; the
// true calibration and board poses are written beside them.
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "synth/sensor.h"

namespace depthgrasp::synth {

struct ChessboardOptions {
  int cols = 8, rows = 6;        // inner corners
  double square_m = 0.04;        // square edge
  double panel_margin_m = 0.12;  // panel beyond the board's outer squares, each side
  int views = 20;
  double min_distance_m = 0.5, max_distance_m = 2.0;
  double max_tilt_deg = 35.0;  // about the board's x and y axes
  double max_roll_deg = 20.0;  // about its normal
  // Depth-only views of a flat wall filling the image (no board, no IR or RGB
  // image), at distances spread over the same range, tilted up to 15 degrees:
  // what constrains a disparity distortion between the boards.
  int wall_views = 0;

  bool Check(std::string* error) const;
};

struct BoardPose {
  cv::Matx33d R;  // depth_from_board: board x along columns, y along rows, z into the board
  cv::Vec3d t;    // metres; board corner (0, 0) in the depth camera frame
};

// A scene with the panel and board at `pose` (and a back wall).
Scene ChessboardScene(const ChessboardOptions& options, const BoardPose& pose);
// Seeded poses whose whole board lies inside both cameras' images.
std::vector<BoardPose> ChessboardPoses(const ChessboardOptions& options,
                                       const Calibration& calibration, uint64_t seed);
// A flat wall at `distance_m` along the optical axis with normal `normal`.
Scene WallScene(double distance_m, const cv::Vec3d& normal);
// Seeded wall normals and distances for `options.wall_views` views.
std::vector<std::pair<double, cv::Vec3d>> WallPoses(const ChessboardOptions& options,
                                                    uint64_t seed);

}  // namespace depthgrasp::synth
