// The command line's shared flags (lib/commands/flags.cc), parsed as the commands parse them.
#include <gtest/gtest.h>

#include <vector>

#include <CLI/CLI.hpp>

#include "apps/app_run.h"
#include "commands/flags.h"

namespace depthgrasp::commands {
namespace {

// `args` parsed by an app with the filter's and the background's flags, as
// `live` adds them.
TrackerOptions Parse(std::vector<std::string> args, CLI::App* app) {
  TrackerOptions t;
  AddFilterFlags(app, &t);
  AddBackgroundFlags(app, &t.background);
  std::reverse(args.begin(), args.end());  // CLI11 parses a reversed vector
  app->parse(args);
  return t;
}

TEST(Flags, AnApplicationsTrackerDefaultsYieldToTheFlagsGiven) {
  const TrackerOptions pen = PenTrackerDefaults();
  CLI::App app;
  const TrackerOptions given =
      Parse({"--kalman-q", "7.5", "--closest-pixels", "12", "--background", "9"}, &app);
  const TrackerOptions t = WithDefaultsNotGiven(app, pen, given);
  // Given: the user's.
  EXPECT_EQ(t.kalman.accel_noise, 7.5);
  EXPECT_EQ(t.closest_pixels, 12);
  EXPECT_EQ(t.background.frames, 9);
  // Not given: the application's, where they differ from the tracking commands'.
  EXPECT_EQ(t.kalman.measurement_sigma_m, pen.kalman.measurement_sigma_m);
  EXPECT_NE(pen.kalman.measurement_sigma_m, TrackerOptions().kalman.measurement_sigma_m);
  EXPECT_EQ(t.kalman.adaptive_noise, pen.kalman.adaptive_noise);
  EXPECT_EQ(t.kalman.manoeuvre_jerk_noise, pen.kalman.manoeuvre_jerk_noise);
  EXPECT_EQ(t.kalman.gentle_jerk_noise, pen.kalman.gentle_jerk_noise);
  EXPECT_EQ(t.closest_min_blob_m2, pen.closest_min_blob_m2);
  // A switch given is the user's too.
  TrackerOptions adaptive = pen;
  adaptive.kalman.adaptive_noise = true;
  CLI::App app2;
  const TrackerOptions fixed = Parse({"--kalman-fixed-r"}, &app2);
  EXPECT_FALSE(WithDefaultsNotGiven(app2, adaptive, fixed).kalman.adaptive_noise);
  CLI::App app3;
  const TrackerOptions none = Parse({}, &app3);
  EXPECT_TRUE(WithDefaultsNotGiven(app3, adaptive, none).kalman.adaptive_noise);
  EXPECT_EQ(WithDefaultsNotGiven(app3, adaptive, none).kalman.accel_noise, pen.kalman.accel_noise);
}

}  // namespace
}  // namespace depthgrasp::commands
