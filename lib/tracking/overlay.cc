#include "tracking/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace depthgrasp {

cv::Mat3b DrawTrackingOverlay(const cv::Mat1f& z, const HandObservation& obs,
                              const TrackFrame& frame) {
  // Depth as grey, near bright; the hand's band tinted.
  cv::Mat3b img(z.size(), cv::Vec3b(0, 0, 0));
  const HandFeatures& f = obs.features;
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) {
      const float d = z(v, u);
      if (!std::isfinite(d)) continue;
      const auto g = static_cast<uchar>(std::clamp(255.0 * (1.0 - (d - 0.4) / 3.0), 30.0, 255.0));
      const bool in_band = obs.hand_found && d >= f.band_near_m && d <= f.band_far_m;
      img(v, u) = in_band ? cv::Vec3b(static_cast<uchar>(g / 3), static_cast<uchar>(g * 0.8), g)
                          : cv::Vec3b(g, g, g);
    }
  if (obs.hand_found) {
    cv::rectangle(img, f.bounding_box, {255, 255, 0}, 1);
    cv::circle(img, f.circle_centre, static_cast<int>(f.circle_radius), {255, 0, 255}, 1);
    cv::Point2f box[4];
    f.oriented_box.points(box);
    for (int i = 0; i < 4; ++i) cv::line(img, box[i], box[(i + 1) % 4], {0, 200, 255}, 1);
    if (!f.hull.empty())
      cv::polylines(img, std::vector<std::vector<cv::Point>>{f.hull}, true, {0, 255, 0}, 1);
    for (const cv::Vec4i& d : f.defects) {
      if (d[3] / 256.0 < 4) continue;
      cv::circle(img, f.contour[static_cast<size_t>(d[2])], 3, {0, 0, 255}, -1);
    }
    // The mask's inscribed circle (the fingers are found around it), and the
    // palm centre reported (the middle of the ridge of the shadow-filled
    // band's circles, where it has one).
    cv::circle(img, f.palm_pixel, static_cast<int>(f.palm_radius_px), {255, 128, 0}, 1);
    const auto palm = obs.points.find("palm_center");
    cv::drawMarker(img, palm != obs.points.end() ? palm->second.pixel : f.palm_pixel, {255, 128, 0},
                   cv::MARKER_CROSS, 12, 2);
    auto label = [&](const char* name, const char* text, cv::Scalar colour) {
      const auto it = obs.points.find(name);
      if (it == obs.points.end()) return;
      cv::circle(img, it->second.pixel, 6, colour, 2);
      // Right of the point and above it, or left of it where the image ends.
      const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, nullptr);
      cv::Point2f at = it->second.pixel + cv::Point2f(8, -8);
      if (at.x + static_cast<float>(size.width) > static_cast<float>(img.cols))
        at.x = it->second.pixel.x - 8 - static_cast<float>(size.width);
      at.y = std::max(at.y, static_cast<float>(size.height));
      cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
    };
    label("thumb_tip", "thumb", {0, 0, 255});
    label("index_tip", "index", {255, 0, 0});
    for (const char* other : {"middle_tip", "ring_tip", "pinky_tip"})
      label(other, "", {200, 200, 200});
    for (const char* w : {"wrist_radial", "wrist_ulnar"}) {
      const auto it = obs.points.find(w);
      if (it != obs.points.end())
        cv::drawMarker(img, it->second.pixel, {0, 255, 255}, cv::MARKER_DIAMOND, 10, 2);
    }
    label("closest", "closest", {0, 0, 255});
  }
  char text[160];
  std::snprintf(text, sizeof text, "frame %lld  %s%s%s%s  %.2f ms",
                static_cast<long long>(frame.frame), ToString(frame.status),
                frame.chirality ? "  " : "", HandName(frame.chirality),
                frame.chirality ? " hand" : "", frame.cpu_ms);
  cv::putText(img, text, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {255, 255, 255}, 1, cv::LINE_AA);
  return img;
}

}  // namespace depthgrasp
