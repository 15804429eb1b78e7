// A blob that is a surface rather than a hand: the plane holding most of it
// (PCL's RANSAC), set aside with what lies behind it for the next search.
// A blob too wide for a hand, or cut by the band, may be a surface a hand is
// held over (a table, a wall): the plane that holds most of it is fitted and
// everything on it, to tol_m in front, or behind it is set aside before the
// search goes on (up to two planes: a table's top and its front).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "tracking/hand/stage.h"

namespace depthgrasp::hand {

struct SupportPlaneOptions {
  double tol_m = 0.01;        // set aside to this distance in front of the plane
  double fit_tol_m = 0.004;   // the plane's fit: inliers within this (or 3 noise sigmas)
  double min_area_m2 = 0.04;  // the plane's surface in the blob: over a hand and forearm

  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Fits the plane holding most of a blob (its half-resolution pixels, w.zh
// and w.labels) and sets it, with what lies behind it, aside for the next
// search (w.planes); false when no plane holds min_area_m2 of the blob.
bool ExcludeSupportPlane(const SupportPlaneOptions& o, const Sensor& s, const NearestBlob& blob,
                         Work& w);

}  // namespace depthgrasp::hand
