// Applications run by name (Apps()): what live mode and its summary see of each.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "apps/app_run.h"
#include "camera/calibration.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

TEST(AppRegistry, EveryApplicationIsFoundRunAndDescribedByName) {
  const Calibration calib = PresetCalibration("rgbdemo");
  std::set<std::string> names;
  for (const AppSpec& spec : Apps()) {
    EXPECT_TRUE(names.insert(spec.name).second) << spec.name << " registered twice";
    EXPECT_EQ(FindApp(spec.name), &spec);
    AppOptions o;
    o.name = spec.name;
    std::string why;
    EXPECT_TRUE(o.Check(&why)) << spec.name << ": " << why;
    const nlohmann::json j = o.ToJson();
    EXPECT_EQ(j.at("name"), spec.name);
    EXPECT_GT(j.size(), 1u) << spec.name << ": its options are in its summary";
    const TrackerOptions t = o.Tracker(TrackerOptions(), calib);
    EXPECT_TRUE(t.Check(&why)) << spec.name << ": " << why;
    EXPECT_EQ(o.Baud(), spec.usual_baud > 0 ? spec.usual_baud : 9600);
    EXPECT_TRUE(AppRun::Make(o, calib, 30.0)) << spec.name;
  }
  EXPECT_EQ(AppNames(), (std::vector<std::string>{"pen", "gestures", "arm"}));
  // Each runs the tracker its offline command runs.
  AppOptions o;
  o.name = "pen";
  EXPECT_EQ(o.Tracker(TrackerOptions(), calib).kind, "closest");
  ASSERT_TRUE(FindApp("pen")->tracker_defaults);
  EXPECT_EQ(FindApp("pen")->tracker_defaults->closest_pixels, PenTrackerDefaults().closest_pixels);
  o.name = "gestures";
  EXPECT_EQ(o.Tracker(TrackerOptions(), calib).kind, "hand");
  EXPECT_EQ(o.Baud(), 115200);
  o.name = "arm";
  o.point = "closest";
  EXPECT_EQ(o.Tracker(TrackerOptions(), calib).kind, "closest");
  o.point = "index_tip";
  EXPECT_EQ(o.Tracker(TrackerOptions(), calib).kind, "hand");
  // Tracking only: no application, no options of one.
  o.name.clear();
  std::string why;
  EXPECT_TRUE(o.Check(&why));
  EXPECT_TRUE(o.ToJson().is_null());
  EXPECT_FALSE(AppRun::Make(o, calib, 30.0));
  o.name = "plotter";
  EXPECT_FALSE(o.Check(&why));
  EXPECT_EQ(why, "app.name = 'plotter': expected one of pen, gestures, arm");
  EXPECT_FALSE(FindApp("plotter"));
}

}  // namespace
}  // namespace depthgrasp
