#include "camera/depth_model.h"

#include <cmath>

#include "core/error.h"
#include "test_util.h"

namespace depthgrasp {
namespace {

TEST(DepthModel, TangentMatchesThePapersFormula) {
  const TangentDepthModel m;  // paper's constants by default
  EXPECT_DOUBLE_EQ(m.k_m, 0.1236);
  EXPECT_DOUBLE_EQ(m.h_rad, 3.5e-4);
  EXPECT_DOUBLE_EQ(m.l_rad, 1.18);
  EXPECT_DOUBLE_EQ(m.o_m, 0.037);
  for (int raw : {400, 600, 800, 1000, 1080})
    EXPECT_NEAR(m.RawToMetres(static_cast<uint16_t>(raw)),
                0.1236 * std::tan(3.5e-4 * raw + 1.18) - 0.037, 1e-12);
  // A hand at ~70 cm reads about raw 641: by hand, 0.1236 tan(1.40435) - 0.037 = 0.700 m.
  EXPECT_NEAR(m.RawToMetres(641), 0.70, 0.005);
  // Past pi/2 the tangent wraps: those codes must be no depth, not negative metres.
  EXPECT_TRUE(std::isnan(m.RawToMetres(1200)));
  EXPECT_TRUE(std::isnan(m.RawToMetres(2046)));
}

TEST(DepthModel, NoDepthCodeNeverMapsToANumber) {
  const TangentDepthModel t;
  const InverseDisparityDepthModel d;
  const FreenectDepthModel f;
  for (const DepthModel* m : std::initializer_list<const DepthModel*>{&t, &d, &f}) {
    EXPECT_TRUE(std::isnan(m->RawToMetres(2047))) << m->Type();
    EXPECT_TRUE(std::isnan(m->RawToMetres(3000))) << m->Type();
    const DepthTable table(*m);
    EXPECT_TRUE(std::isnan(table[2047])) << m->Type();
    EXPECT_TRUE(std::isnan(table[60000])) << m->Type();
    for (int r = 0; r < 2048; ++r) {
      const float z = table[static_cast<uint16_t>(r)];
      if (!std::isnan(z)) {
        EXPECT_GT(z, 0.0f);
        EXPECT_LE(z, m->max_range_m);
      }
    }
  }
}

// The corrected table against Herrera's formula evaluated directly:
// z = 1 / (c1 (d + D(u, v) exp(alpha0 - alpha1 d)) + c0), exact for inverse
// disparity; a zero distortion gives the model's own depths.
TEST(DepthModel, DisparityDistortionCorrectsPerPixelAsHerrerasFormula) {
  const InverseDisparityDepthModel m;
  const DisparityDistortion d = HerreraLikeDistortion({640, 480}, 5.0);
  const DepthTable table(m, d);
  ASSERT_NE(table.correction(), nullptr);
  for (int raw : {450, 600, 759, 900, 1000})
    for (const cv::Point p : {cv::Point(0, 0), cv::Point(320, 240), cv::Point(611, 37)}) {
      const double code = raw + d.At(p.x, p.y) * d.Decay(raw);
      const double want = 1.0 / (m.c1_per_m * code + m.c0_per_m);
      EXPECT_NEAR(table.At(p.x, p.y, static_cast<uint16_t>(raw)), want, 2e-6 * want)
          << raw << " at " << p;
    }
  EXPECT_TRUE(std::isnan(table.At(3, 3, 2047)));
  const DepthTable zero(m, DisparityDistortion::Zero({640, 480}, {5, 4}));
  const DepthTable plain(m);
  EXPECT_EQ(plain.correction(), nullptr);
  for (int raw = plain.first_valid(); raw <= plain.last_valid(); raw += 7)
    EXPECT_FLOAT_EQ(zero.At(100, 100, static_cast<uint16_t>(raw)),
                    plain[static_cast<uint16_t>(raw)]);
  // The tangent model, first order in the correction: within 0.1 % of the
  // model evaluated at the corrected (fractional) code.
  const TangentDepthModel t;
  const DepthTable tt(t, d);
  for (int raw : {500, 640, 800}) {
    const double code = raw + d.At(0, 0) * d.Decay(raw);
    const double want = t.k_m * std::tan(t.h_rad * code + t.l_rad) - t.o_m;
    EXPECT_NEAR(tt.At(0, 0, static_cast<uint16_t>(raw)), want, 1e-3 * want) << raw;
  }
}

TEST(DepthModel, RawMetricRawRoundTripForEveryModel) {
  const TangentDepthModel t;
  const InverseDisparityDepthModel d;
  const FreenectDepthModel f;
  for (const DepthModel* m : std::initializer_list<const DepthModel*>{&t, &d, &f}) {
    const DepthTable table(*m);
    ASSERT_GE(table.first_valid(), 0) << m->Type();
    int exact = 0, total = 0;
    for (int r = table.first_valid(); r <= table.last_valid(); ++r) {
      const float z = table[static_cast<uint16_t>(r)];
      const uint16_t back = table.MetresToRaw(z);
      // libfreenect's integer millimetres make near codes share a value; the
      // depth, not the code, must then survive the round trip.
      EXPECT_EQ(table[back], z) << m->Type() << " code " << r;
      exact += back == r;
      ++total;
    }
    if (m->Type() != "freenect") {
      EXPECT_EQ(exact, total) << m->Type();
    }
    EXPECT_EQ(table.MetresToRaw(-1.0), 2047);
    EXPECT_EQ(table.MetresToRaw(NAN), 2047);
    EXPECT_EQ(table.MetresToRaw(100.0), 2047);
  }
}

TEST(DepthModel, InverseDisparityIsBurrusFormula) {
  const InverseDisparityDepthModel m;
  for (int raw : {500, 700, 900, 1050})
    EXPECT_NEAR(m.RawToMetres(static_cast<uint16_t>(raw)),
                1.0 / (raw * -0.0030711016 + 3.3309495161), 1e-12);
}

TEST(DepthModel, FreenectZeroPlaneAnchorsAndAgreementWithRgbdemo) {
  // fakenect-table-hands device.json values.
  FreenectDepthModel m;
  m.dcmos_emitter_distance = 7.5;
  m.reference_distance = 120;
  m.reference_pixel_size = 0.10419999808073044;
  m.const_shift = 200;
  // The zero plane (1200 mm) lies at raw = 4 const_shift + 4 * 0.375 = 801.5; by hand,
  // raw 801 gives 10 (120 - 1.563 / 7.513) = 1197.9 mm and raw 802 1202.1 mm.
  EXPECT_NEAR(m.RawToMetres(801), 1.197, 1e-9);
  EXPECT_NEAR(m.RawToMetres(802), 1.202, 1e-9);
  // Whole millimetres, like freenect_raw_to_mm's uint16 result.
  for (int r = 400; r < 1050; r += 37) {
    const double mm = m.RawToMetres(static_cast<uint16_t>(r)) * 1e3;
    EXPECT_NEAR(mm, std::round(mm), 1e-9);
  }
  // Two independent Kinect v1 models agree within a few percent over 0.6-4 m.
  const InverseDisparityDepthModel burrus;
  for (int r = 550; r <= 1030; r += 40) {
    const double a = m.RawToMetres(static_cast<uint16_t>(r)),
                 b = burrus.RawToMetres(static_cast<uint16_t>(r));
    EXPECT_NEAR(a / b, 1.0, 0.06) << "raw " << r << ": " << a << " vs " << b;
  }
}

TEST(DepthModel, FromDeviceJson) {
  const nlohmann::json device = {{"reg_info",
                                  {{"zero_plane_info",
                                    {{"dcmos_emitter_distance", 7.5},
                                     {"dcmos_rcmos_distance", 2.4},
                                     {"reference_distance", 120},
                                     {"reference_pixel_size", 0.1042}}}}},
                                 {"const_shift", 200}};
  const FreenectDepthModel m = FreenectDepthModel::FromDeviceJson(device, "device.json");
  EXPECT_DOUBLE_EQ(m.reference_pixel_size, 0.1042);
  nlohmann::json broken = device;
  broken["reg_info"]["zero_plane_info"].erase("reference_distance");
  test::ExpectThrowWith<DataError>(
      [&] { FreenectDepthModel::FromDeviceJson(broken, "device.json"); },
      {"device.json", "reg_info.zero_plane_info.reference_distance", "missing"});
}

TEST(DepthModel, ChecksNameTheField) {
  TangentDepthModel t;
  t.k_m = -1;
  std::string why;
  EXPECT_FALSE(t.Check(&why));
  EXPECT_NE(why.find("depth_model.K_m = -1"), std::string::npos) << why;
  InverseDisparityDepthModel d;
  d.c1_per_m = NAN;
  EXPECT_FALSE(d.Check(&why));
  EXPECT_NE(why.find("c1_per_m"), std::string::npos) << why;
  EXPECT_NE(why.find("finite"), std::string::npos) << why;
}

}  // namespace
}  // namespace depthgrasp
