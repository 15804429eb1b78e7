// The static scene, learned from the first frames of a run: per pixel the
// median metric depth and its spread. Afterwards only foreground can be a hand
// or a pen: valid pixels nearer than the background by more than its noise.
// The background then only moves back, where what it learned has left.
// Shared by the trackers (`--background N`) and the applications built on them.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace depthgrasp {

struct BackgroundOptions {
  int frames = 0;              // frames learned from the start of a run; 0 = no background model
  double min_margin_m = 0.02;  // foreground lies at least this far in front of the background
  double sigmas = 4.0;         // ... and this many of the pixel's spread and of the sensor's noise
  int open_px = 1;             // radius of the opening that removes speckle from the mask
  int uncover_frames = 15;     // a pixel read farther than its background (beyond the margin)
                               // in this many frames in a row takes the new depth: what was
                               // learned there has left (0 = the background never changes)
  bool enabled() const { return frames > 0; }
  bool Check(std::string* error) const;
  nlohmann::json ToJson() const;
};

// Kinect v1 depth noise (one sigma, metres) at depth z: 1.425e-3 z^2
// (Khoshelham and Elberink, Sensors 2012).
double KinectDepthSigmaM(double z_m);

class BackgroundModel {
 public:
  explicit BackgroundModel(const BackgroundOptions& options);
  // Whether frames are still being learned (always false when disabled).
  bool learning() const { return options_.enabled() && !learned_; }
  bool ready() const { return learned_; }
  // Learns one frame (metric depth, 0 = no depth) while learning; ignored afterwards.
  void Learn(const cv::Mat1f& z_m);
  // 255 where z_m has depth nearer than the background's threshold. Pixels that
  // never had depth while learning are foreground wherever they have depth now.
  cv::Mat1b Foreground(const cv::Mat1f& z_m) const;
  // Clears (sets to 0, no depth) every pixel of z_m that is not foreground.
  void Apply(cv::Mat1f* z_m) const;
  // After learning, with each frame: the background only moves back. Where a
  // pixel has read farther than the background by more than its margin for
  // uncover_frames frames in a row, what was learned there was in front of
  // the scene and has left (a hand in view while learning); the background
  // takes the pixel's depth now. Nothing in front of the scene is ever learned.
  void Uncover(const cv::Mat1f& z_m);
  // Pixels whose background Uncover has moved back so far.
  int64_t uncovered() const { return uncovered_; }
  // Per pixel: median depth (0 = never valid), spread (1.4826 MAD), threshold.
  const cv::Mat1f& median_m() const { return median_; }
  const cv::Mat1f& spread_m() const { return spread_; }
  const cv::Mat1f& threshold_m() const { return threshold_; }
  // Share of pixels with a learned depth.
  double valid_share() const;
  const BackgroundOptions& options() const { return options_; }

 private:
  void Finish();
  // The pixel's background: depth z with spread s, and its bounds.
  void Set(int v, int u, float z, double spread);

  BackgroundOptions options_;
  std::vector<cv::Mat1f> frames_;
  cv::Mat1f median_, spread_, threshold_;
  cv::Mat1f far_;     // a depth beyond this is behind the background (its margin past it)
  cv::Mat1w behind_;  // frames in a row each pixel has read farther than its background
  int64_t uncovered_ = 0;
  bool learned_ = false;
  mutable cv::Mat1b mask_;
};

}  // namespace depthgrasp
