// The background model against scenes with known depth: a noisy wall,
// flickering and never-valid pixels, and objects at known distances in front.
#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "tracking/background.h"

namespace depthgrasp {
namespace {

// A wall at 1.5 m with 2 mm noise; columns 0-19 flicker (no depth every other
// frame); the rectangle (600, 0, 40, 60) never has depth.
cv::Mat1f Wall(std::mt19937* rng, int frame) {
  std::normal_distribution<float> noise(0.0f, 0.002f);
  cv::Mat1f z(480, 640);
  for (int v = 0; v < z.rows; ++v)
    for (int u = 0; u < z.cols; ++u) z(v, u) = 1.5f + noise(*rng);
  if (frame % 2) z.colRange(0, 20).setTo(0.0f);
  z(cv::Rect(600, 0, 40, 60)).setTo(0.0f);
  return z;
}

BackgroundModel Learned(std::mt19937* rng, int open_px = 1) {
  const int frames = 15;
  BackgroundOptions o;
  o.frames = frames;
  o.open_px = open_px;
  BackgroundModel m(o);
  for (int i = 0; i < frames; ++i) {
    EXPECT_TRUE(m.learning());
    m.Learn(Wall(rng, i));
  }
  EXPECT_FALSE(m.learning());
  EXPECT_TRUE(m.ready());
  return m;
}

TEST(Background, LearnsMedianAndSpread) {
  std::mt19937 rng(3);
  const BackgroundModel m = Learned(&rng);
  EXPECT_NEAR(cv::mean(m.median_m()(cv::Rect(100, 100, 400, 300)))[0], 1.5, 2e-4);
  // 1.4826 MAD of 15 samples estimates the 2 mm sigma.
  EXPECT_NEAR(cv::mean(m.spread_m()(cv::Rect(100, 100, 400, 300)))[0], 0.002, 0.0003);
  EXPECT_EQ(m.median_m()(10, 610), 0.0f);        // never valid
  EXPECT_NEAR(m.median_m()(200, 5), 1.5, 0.01);  // flickering: median of its valid samples
  EXPECT_NEAR(m.valid_share(), 1.0 - 40.0 * 60 / (640 * 480), 1e-9);
}

TEST(Background, TheStaticSceneIsNotForeground) {
  std::mt19937 rng(4);
  const BackgroundModel m = Learned(&rng);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(cv::countNonZero(m.Foreground(Wall(&rng, i))), 0) << i;
}

TEST(Background, ObjectsInFrontAreForegroundBeyondTheMargin) {
  std::mt19937 rng(5);
  const BackgroundModel m = Learned(&rng, 0);  // no opening: exact counts
  cv::Mat1f z = Wall(&rng, 0);
  const cv::Rect near(100, 100, 80, 60), touching(300, 100, 80, 60), hole(605, 5, 30, 40);
  z(near).setTo(1.0f);       // 50 cm in front
  z(touching).setTo(1.49f);  // 1 cm in front: within the 2 cm margin
  z(hole).setTo(2.5f);       // behind the wall, but where the background never had depth
  const cv::Mat1b fg = m.Foreground(z);
  EXPECT_EQ(cv::countNonZero(fg(near)), near.area());
  EXPECT_EQ(cv::countNonZero(fg(touching)), 0);
  EXPECT_EQ(cv::countNonZero(fg(hole)), hole.area());
  EXPECT_EQ(cv::countNonZero(fg), near.area() + hole.area());
  // Apply clears everything else.
  m.Apply(&z);
  EXPECT_EQ(cv::countNonZero(z), near.area() + hole.area());
  EXPECT_EQ(z(120, 120), 1.0f);
}

TEST(Background, OpeningRemovesSpeckle) {
  std::mt19937 rng(6);
  const BackgroundModel m = Learned(&rng);
  cv::Mat1f z = Wall(&rng, 0);
  z(200, 200) = 1.0f;                         // a lone pixel in front: speckle
  z(cv::Rect(300, 300, 20, 20)).setTo(1.0f);  // an object
  const cv::Mat1b fg = m.Foreground(z);
  EXPECT_EQ(fg(200, 200), 0);
  EXPECT_EQ(fg(310, 310), 255);
  EXPECT_GE(cv::countNonZero(fg), 400 - 4);  // the opening rounds the corners only
  EXPECT_LE(cv::countNonZero(fg), 400);
}

// An object held in front of the wall while learning, which then leaves: its
// place is background at the object's depth, so the object back there is not
// foreground. Once the wall has been read there for uncover_frames frames in
// a row the background moves back to it, and the object is foreground again.
// A single frame of the wall (a flicker) moves nothing, and nothing nearer
// than the background is ever learned.
TEST(Background, WhatWasLearnedInFrontAndLeftIsUncovered) {
  std::mt19937 rng(7);
  BackgroundOptions o;
  o.frames = 15;
  o.open_px = 0;
  BackgroundModel m(o);
  const cv::Rect object(200, 150, 60, 40), other(400, 300, 30, 30);
  auto with_object = [&](int i, const cv::Rect& where) {
    cv::Mat1f z = Wall(&rng, i);
    z(where).setTo(0.8f);
    return z;
  };
  for (int i = 0; i < o.frames; ++i) m.Learn(with_object(i, object));
  EXPECT_EQ(cv::countNonZero(m.Foreground(with_object(0, object))(object)), 0);
  // One frame of the wall there, then the object back: nothing moved.
  m.Uncover(Wall(&rng, 0));
  m.Uncover(with_object(0, object));
  EXPECT_EQ(m.uncovered(), 0);
  // The object elsewhere for uncover_frames frames: its old place shows the
  // wall; the other place, in front of the background, stays as it was.
  for (int i = 0; i < o.uncover_frames - 1; ++i) m.Uncover(with_object(i, other));
  EXPECT_EQ(m.uncovered(), 0);
  EXPECT_EQ(cv::countNonZero(m.Foreground(with_object(0, object))(object)), 0);
  m.Uncover(with_object(0, other));
  EXPECT_EQ(m.uncovered(), object.area());
  EXPECT_NEAR(m.median_m()(170, 230), 1.5, 0.01);
  EXPECT_NEAR(m.median_m()(310, 410), 1.5, 0.01);
  EXPECT_EQ(cv::countNonZero(m.Foreground(with_object(0, object))(object)), object.area());
  EXPECT_EQ(cv::countNonZero(m.Foreground(Wall(&rng, 0))), 0);
  // Off: the background never changes.
  o.uncover_frames = 0;
  BackgroundModel fixed(o);
  for (int i = 0; i < o.frames; ++i) fixed.Learn(with_object(i, object));
  for (int i = 0; i < 30; ++i) fixed.Uncover(Wall(&rng, i));
  EXPECT_EQ(fixed.uncovered(), 0);
  EXPECT_EQ(cv::countNonZero(fixed.Foreground(with_object(0, object))(object)), 0);
}

TEST(Background, MarginGrowsWithTheSensorNoise) {
  // At 3.5 m the Kinect's noise is 17 mm: 4 sigma is 70 mm, more than the 2 cm margin.
  EXPECT_NEAR(KinectDepthSigmaM(3.5), 0.01746, 1e-4);
  BackgroundOptions o;
  o.frames = 1;
  BackgroundModel m(o);
  m.Learn(cv::Mat1f(10, 10, 3.5f));
  EXPECT_NEAR(m.threshold_m()(5, 5), 3.5 - 4 * KinectDepthSigmaM(3.5), 1e-6);
  EXPECT_EQ(cv::countNonZero(m.Foreground(cv::Mat1f(10, 10, 3.45f))), 0);
  EXPECT_EQ(cv::countNonZero(m.Foreground(cv::Mat1f(10, 10, 3.40f))), 100);
}

TEST(Background, RejectsBadOptionsAndSizes) {
  BackgroundOptions o;
  o.frames = -1;
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_EQ(why, "background.frames = -1: must be >= 0");
  EXPECT_THROW(BackgroundModel{o}, UsageError);
  o.frames = 1;
  BackgroundModel m(o);
  m.Learn(cv::Mat1f(10, 10, 1.0f));
  EXPECT_THROW(m.Foreground(cv::Mat1f(20, 10, 1.0f)), DataError);
}

}  // namespace
}  // namespace depthgrasp
