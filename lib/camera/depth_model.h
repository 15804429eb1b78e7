// Depth models: Kinect v1 11-bit raw disparity code -> metric z (metres, along
// the depth camera's optical axis) and back. Every model is evaluated through a
// 2048-entry DepthTable; code 2047 and codes outside a model's valid domain map
// to NaN ("no depth"), never to a number.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "camera/disparity_distortion.h"

namespace depthgrasp {

// The Kinect v1's projector-to-IR-camera baseline, along the image's rows
// (the projector at +x): disparity and the sensor's shadows scale with it.
constexpr double kKinectBaselineM = 0.075;

class DepthModel {
 public:
  virtual ~DepthModel() = default;
  // "tangent", "inverse_disparity" or "freenect".
  virtual std::string Type() const = 0;
  // Named parameters in the units their names carry.
  virtual std::vector<std::pair<std::string, double>> Parameters() const = 0;
  virtual std::unique_ptr<DepthModel> Clone() const = 0;

  // z in metres, NaN for 2047, codes above it, and codes outside the valid domain
  // (z not positive, or beyond max_range_m).
  double RawToMetres(uint16_t raw) const;
  // False with a message naming the bad parameter (e.g. "depth_model.K_m = -1: must be > 0").
  virtual bool Check(std::string* error) const;

  // Beyond this the sensor reports nothing useful (libfreenect uses 10 m).
  double max_range_m = 10.0;

 protected:
  // The model's formula for a code 0..2046; may return anything outside its domain.
  virtual double Evaluate(uint16_t raw) const = 0;
};

// The source paper's model: z = K tan(H d_raw + L) - O.
class TangentDepthModel : public DepthModel {
 public:
  TangentDepthModel() = default;
  TangentDepthModel(double k_m, double h_rad, double l_rad, double o_m)
      : k_m(k_m), h_rad(h_rad), l_rad(l_rad), o_m(o_m) {}
  std::string Type() const override { return "tangent"; }
  std::vector<std::pair<std::string, double>> Parameters() const override;
  std::unique_ptr<DepthModel> Clone() const override {
    return std::make_unique<TangentDepthModel>(*this);
  }
  bool Check(std::string* error) const override;

  double k_m = 0.1236;    // K: scale, metres
  double h_rad = 3.5e-4;  // H: radians per raw code
  double l_rad = 1.18;    // L: offset, radians
  double o_m = 0.037;     // O: offset, metres

 protected:
  double Evaluate(uint16_t raw) const override;
};

// Inverse disparity: z = 1 / (c1 d_raw + c0) (RGBDemo/Burrus).
class InverseDisparityDepthModel : public DepthModel {
 public:
  InverseDisparityDepthModel() = default;
  InverseDisparityDepthModel(double c0, double c1) : c0_per_m(c0), c1_per_m(c1) {}
  std::string Type() const override { return "inverse_disparity"; }
  std::vector<std::pair<std::string, double>> Parameters() const override;
  std::unique_ptr<DepthModel> Clone() const override {
    return std::make_unique<InverseDisparityDepthModel>(*this);
  }
  bool Check(std::string* error) const override;

  double c0_per_m = 3.3309495161;   // 1/m
  double c1_per_m = -0.0030711016;  // 1/m per raw code

 protected:
  double Evaluate(uint16_t raw) const override;
};

// libfreenect's raw-to-millimetre table (src/registration.c, freenect_raw_to_mm),
// from the device's zero-plane parameters, truncated to whole millimetres as
// libfreenect does. Values follow device.json's units.
class FreenectDepthModel : public DepthModel {
 public:
  std::string Type() const override { return "freenect"; }
  std::vector<std::pair<std::string, double>> Parameters() const override;
  std::unique_ptr<DepthModel> Clone() const override {
    return std::make_unique<FreenectDepthModel>(*this);
  }
  bool Check(std::string* error) const override;
  // Reads reg_info.zero_plane_info and const_shift from a fakenect device.json.
  // Throws DataError naming the missing field.
  static FreenectDepthModel FromDeviceJson(const nlohmann::json& device, const std::string& file);

  double dcmos_emitter_distance = 7.5;   // cm, emitter to depth CMOS
  double reference_distance = 120.0;     // zero-plane distance in libfreenect's units (cm)
  double reference_pixel_size = 0.1042;  // mm per reference pixel
  double const_shift = 200.0;            // raw code offset (device.json const_shift)
  double param_coeff = 4.0;              // libfreenect constant
  double shift_scale = 10.0;             // libfreenect constant

 protected:
  double Evaluate(uint16_t raw) const override;
};

// 2048 metric depths (float metres, NaN = no depth), one per raw code. Building it
// costs 2048 model evaluations; per-pixel work is then a single load.
//
// With a disparity distortion the depth also depends on the pixel: the table
// then holds, per code, the inverse depth w(d) and its change for one code of
// correction times the decay, g(d) = w'(d) exp(alpha0 - alpha1 d), so that a
// pixel's depth is 1 / (w(d) + D(u, v) g(d)): one multiply-add and a reciprocal.
// That is exact for the inverse-disparity model (w is linear in d) and first
// order in the correction for the others.
class DepthTable {
 public:
  explicit DepthTable(const DepthModel& model);
  DepthTable(const DepthModel& model, const DisparityDistortion& distortion);
  const float* data() const { return table_.data(); }
  // The uncorrected depth of a code (the depth at a pixel where D is zero).
  float operator[](uint16_t raw) const { return table_[raw < 2047 ? raw : 2047]; }
  // The depth of code `raw` at pixel (u, v), corrected when the table is.
  float At(int u, int v, uint16_t raw) const;
  // The code whose depth is nearest to z (2047 if z is outside the valid range).
  uint16_t MetresToRaw(double z_m) const;
  // Valid codes [first_valid, last_valid]; depth increases with the code.
  int first_valid() const { return first_; }
  int last_valid() const { return last_; }

  struct Correction {
    cv::Mat1f map;  // D at every pixel (raw codes)
    // Per code, interleaved (one load for both): the inverse depth w (1/m,
    // NaN = no depth) and g = w'(d) exp(alpha0 - alpha1 d).
    std::array<std::array<float, 2>, 2048> wg{};
    float max_range_m = 10.0f;
    float Depth(float d_uv, uint16_t raw) const {
      const uint16_t r = raw < 2047 ? raw : 2047;
      const float z = 1.0f / (wg[r][0] + d_uv * wg[r][1]);
      return z > 0.0f && z <= max_range_m ? z : std::numeric_limits<float>::quiet_NaN();
    }
  };
  // Null without a disparity distortion.
  const Correction* correction() const { return correction_.get(); }

 private:
  std::array<float, 2048> table_;
  int first_ = -1, last_ = -1;
  bool increasing_ = true;
  std::shared_ptr<const Correction> correction_;
};

inline float DepthTable::At(int u, int v, uint16_t raw) const {
  return correction_ ? correction_->Depth(correction_->map(v, u), raw) : (*this)[raw];
}

// Writes/reads the model as a FileStorage map {type: ..., <parameters>}.
void WriteDepthModel(cv::FileStorage& fs, const DepthModel& model);
// Throws DataError naming `file` and the field ("depth_model.K_m: missing").
std::unique_ptr<DepthModel> ReadDepthModel(const cv::FileNode& node, const std::string& file);

}  // namespace depthgrasp
