// A point's filtered state at one time, the one type the tracker's filter
// gives, track.csv records (_x.._z, _vx.._vz at t_s) and the haptic driver
// extrapolates between frames.
#pragma once

#include <opencv2/core.hpp>

namespace depthgrasp {

struct PointState {
  double t_s = 0;                   // on the filter's clock (TrackFrame::t_s)
  cv::Vec3d position_m{0, 0, 0};    // camera frame, metres
  cv::Vec3d velocity_m_s{0, 0, 0};  // metres per second
  // The point carried on at its velocity to time t.
  cv::Vec3d PositionAt(double t) const { return position_m + (t - t_s) * velocity_m_s; }
};

}  // namespace depthgrasp
