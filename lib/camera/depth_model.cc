#include "camera/depth_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/frame.h"

namespace depthgrasp {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool Fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

bool CheckFinite(const DepthModel& m, std::string* error) {
  for (const auto& [name, value] : m.Parameters())
    if (!std::isfinite(value))
      return Fail(error,
                  "depth_model." + name + " = " + std::to_string(value) + ": must be finite");
  return true;
}

// Depth must increase with the code over the model's valid codes.
bool CheckMonotonic(const DepthModel& m, std::string* error) {
  DepthTable t(m);
  if (t.first_valid() < 0)
    return Fail(error, "depth_model (" + m.Type() + "): no raw code maps to a valid depth");
  double prev = -1;
  for (int r = t.first_valid(); r <= t.last_valid(); ++r) {
    const double z = t[static_cast<uint16_t>(r)];
    if (!std::isfinite(z))
      return Fail(error, "depth_model (" + m.Type() + "): valid codes are not contiguous (code " +
                             std::to_string(r) + ")");
    if (z < prev)
      return Fail(error, "depth_model (" + m.Type() +
                             "): depth must grow with the raw code (code " + std::to_string(r) +
                             ")");
    prev = z;
  }
  return true;
}
}  // namespace

double DepthModel::RawToMetres(uint16_t raw) const {
  if (raw >= kRawNoDepth) return kNaN;
  const double z = Evaluate(raw);
  if (!(z > 0.0) || !(z <= max_range_m)) return kNaN;
  return z;
}

bool DepthModel::Check(std::string* error) const {
  if (!CheckFinite(*this, error)) return false;
  if (!(max_range_m > 0))
    return Fail(error,
                "depth_model.max_range_m = " + std::to_string(max_range_m) + ": must be > 0");
  return CheckMonotonic(*this, error);
}

// --- tangent ---------------------------------------------------------------

double TangentDepthModel::Evaluate(uint16_t raw) const {
  const double angle = h_rad * raw + l_rad;
  // Past pi/2 the tangent wraps to negative values: outside the domain.
  if (!(angle > -M_PI_2 && angle < M_PI_2)) return kNaN;
  return k_m * std::tan(angle) - o_m;
}

std::vector<std::pair<std::string, double>> TangentDepthModel::Parameters() const {
  return {
      {"K_m", k_m}, {"H_rad", h_rad}, {"L_rad", l_rad}, {"O_m", o_m}, {"max_range_m", max_range_m}};
}

bool TangentDepthModel::Check(std::string* error) const {
  if (!CheckFinite(*this, error)) return false;
  if (!(k_m > 0)) return Fail(error, "depth_model.K_m = " + std::to_string(k_m) + ": must be > 0");
  if (!(h_rad > 0))
    return Fail(error, "depth_model.H_rad = " + std::to_string(h_rad) + ": must be > 0");
  return DepthModel::Check(error);
}

// --- inverse disparity -------------------------------------------------------

double InverseDisparityDepthModel::Evaluate(uint16_t raw) const {
  const double d = c1_per_m * raw + c0_per_m;
  return d > 0 ? 1.0 / d : kNaN;
}

std::vector<std::pair<std::string, double>> InverseDisparityDepthModel::Parameters() const {
  return {{"c0_per_m", c0_per_m}, {"c1_per_m", c1_per_m}, {"max_range_m", max_range_m}};
}

bool InverseDisparityDepthModel::Check(std::string* error) const {
  if (!CheckFinite(*this, error)) return false;
  if (!(c1_per_m < 0))
    return Fail(error, "depth_model.c1_per_m = " + std::to_string(c1_per_m) +
                           ": must be < 0 (depth grows with the code)");
  return DepthModel::Check(error);
}

// --- libfreenect ---------------------------------------------------------------

double FreenectDepthModel::Evaluate(uint16_t raw) const {
  // freenect_raw_to_mm: S2D_CONST_OFFSET = 0.375, result truncated to uint16 mm.
  const double fixed_ref_x = ((raw - (param_coeff * const_shift)) / param_coeff) - 0.375;
  const double metric = fixed_ref_x * reference_pixel_size;
  const double denom = dcmos_emitter_distance - metric;
  if (!(denom > 0)) return kNaN;
  const double mm = shift_scale * ((metric * reference_distance / denom) + reference_distance);
  if (!(mm >= 1.0) || mm >= 65536.0) return kNaN;
  return std::floor(mm) * 1e-3;
}

std::vector<std::pair<std::string, double>> FreenectDepthModel::Parameters() const {
  return {{"dcmos_emitter_distance", dcmos_emitter_distance},
          {"reference_distance", reference_distance},
          {"reference_pixel_size", reference_pixel_size},
          {"const_shift", const_shift},
          {"param_coeff", param_coeff},
          {"shift_scale", shift_scale},
          {"max_range_m", max_range_m}};
}

bool FreenectDepthModel::Check(std::string* error) const {
  if (!CheckFinite(*this, error)) return false;
  for (const auto& [name, value] : Parameters())
    if (!(value > 0))
      return Fail(error, "depth_model." + name + " = " + std::to_string(value) + ": must be > 0");
  return DepthModel::Check(error);
}

FreenectDepthModel FreenectDepthModel::FromDeviceJson(const nlohmann::json& device,
                                                      const std::string& file) {
  auto need = [&](const nlohmann::json& obj, const char* key,
                  const std::string& path) -> const nlohmann::json& {
    if (!obj.is_object() || !obj.contains(key) || !obj[key].is_number())
      throw DataError({file}, path + ": missing or not a number");
    return obj[key];
  };
  if (!device.contains("reg_info") || !device["reg_info"].contains("zero_plane_info"))
    throw DataError({file}, "reg_info.zero_plane_info: missing");
  const auto& zp = device["reg_info"]["zero_plane_info"];
  FreenectDepthModel m;
  m.dcmos_emitter_distance =
      need(zp, "dcmos_emitter_distance", "reg_info.zero_plane_info.dcmos_emitter_distance")
          .get<double>();
  m.reference_distance =
      need(zp, "reference_distance", "reg_info.zero_plane_info.reference_distance").get<double>();
  m.reference_pixel_size =
      need(zp, "reference_pixel_size", "reg_info.zero_plane_info.reference_pixel_size")
          .get<double>();
  m.const_shift = device.contains("const_shift")
                      ? need(device, "const_shift", "const_shift").get<double>()
                      : 200.0;
  return m;
}

// --- table -------------------------------------------------------------------

DepthTable::DepthTable(const DepthModel& model) {
  for (int r = 0; r < 2048; ++r) {
    const double z = model.RawToMetres(static_cast<uint16_t>(r));
    table_[r] = static_cast<float>(z);
    if (std::isfinite(z)) {
      if (first_ < 0) first_ = r;
      last_ = r;
    }
  }
  table_[kRawNoDepth] = std::numeric_limits<float>::quiet_NaN();
  for (int r = first_; r >= 0 && r < last_; ++r)
    if (!(table_[r + 1] >= table_[r])) increasing_ = false;
}

DepthTable::DepthTable(const DepthModel& model, const DisparityDistortion& distortion)
    : DepthTable(model) {
  auto c = std::make_shared<Correction>();
  c->map = distortion.Map();
  c->max_range_m = static_cast<float>(model.max_range_m);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < 2048; ++r) c->wg[r][0] = std::isfinite(table_[r]) ? 1.0f / table_[r] : nan;
  // w'(d) by central differences of the inverse depth (one-sided at the ends of
  // the valid range), in double from the model itself.
  auto inv = [&](int r) { return 1.0 / model.RawToMetres(static_cast<uint16_t>(r)); };
  for (int r = 0; r < 2048; ++r) {
    if (!std::isfinite(c->wg[r][0])) {
      c->wg[r][1] = 0.0f;
      continue;
    }
    const bool lo = r > first_, hi = r < last_;
    const double slope = lo && hi ? 0.5 * (inv(r + 1) - inv(r - 1))
                         : hi     ? inv(r + 1) - inv(r)
                         : lo     ? inv(r) - inv(r - 1)
                                  : 0.0;
    c->wg[r][1] = static_cast<float>(slope * distortion.Decay(r));
  }
  correction_ = std::move(c);
}

uint16_t DepthTable::MetresToRaw(double z_m) const {
  if (first_ < 0 || !std::isfinite(z_m)) return kRawNoDepth;
  const float lo = table_[first_], hi = table_[last_];
  // Half a code step of slack at either end of the valid range.
  if (z_m < lo - 0.5 * (table_[first_ + (first_ < last_ ? 1 : 0)] - lo) ||
      z_m > hi + 0.5 * (hi - table_[last_ - (last_ > first_ ? 1 : 0)]))
    return kRawNoDepth;
  int best = first_;
  if (increasing_) {
    const float* begin = table_.data() + first_;
    const float* end = table_.data() + last_ + 1;
    const float* it = std::lower_bound(begin, end, static_cast<float>(z_m));
    best = static_cast<int>(it - table_.data());
    if (best > last_) best = last_;
    if (best > first_ && std::abs(table_[best - 1] - z_m) <= std::abs(table_[best] - z_m)) --best;
  } else {
    double err = 1e300;
    for (int r = first_; r <= last_; ++r) {
      if (!std::isfinite(table_[r])) continue;
      const double e = std::abs(table_[r] - z_m);
      if (e < err) err = e, best = r;
    }
  }
  return static_cast<uint16_t>(best);
}

// --- file I/O ------------------------------------------------------------------

void WriteDepthModel(cv::FileStorage& fs, const DepthModel& model) {
  fs << "{"
     << "type" << model.Type();
  for (const auto& [name, value] : model.Parameters()) fs << name << value;
  fs << "}";
}

std::unique_ptr<DepthModel> ReadDepthModel(const cv::FileNode& node, const std::string& file) {
  if (node.empty() || !node.isMap()) throw DataError({file}, "depth_model: missing");
  const cv::FileNode type_node = node["type"];
  if (type_node.empty() || !type_node.isString())
    throw DataError({file}, "depth_model.type: missing");
  const std::string type = type_node.string();
  std::unique_ptr<DepthModel> model;
  if (type == "tangent")
    model = std::make_unique<TangentDepthModel>();
  else if (type == "inverse_disparity")
    model = std::make_unique<InverseDisparityDepthModel>();
  else if (type == "freenect")
    model = std::make_unique<FreenectDepthModel>();
  else
    throw DataError({file}, "depth_model.type = '" + type +
                                "': expected tangent, inverse_disparity or freenect");

  auto get = [&](const char* name, bool required, double* out) {
    const cv::FileNode n = node[name];
    if (n.empty()) {
      if (required) throw DataError({file}, std::string("depth_model.") + name + ": missing");
      return;
    }
    if (!n.isReal() && !n.isInt())
      throw DataError({file}, std::string("depth_model.") + name + ": not a number");
    *out = static_cast<double>(n);
    if (!std::isfinite(*out))
      throw DataError({file}, std::string("depth_model.") + name + ": not finite");
  };
  get("max_range_m", false, &model->max_range_m);
  if (auto* t = dynamic_cast<TangentDepthModel*>(model.get())) {
    get("K_m", true, &t->k_m);
    get("H_rad", true, &t->h_rad);
    get("L_rad", true, &t->l_rad);
    get("O_m", true, &t->o_m);
  } else if (auto* d = dynamic_cast<InverseDisparityDepthModel*>(model.get())) {
    get("c0_per_m", true, &d->c0_per_m);
    get("c1_per_m", true, &d->c1_per_m);
  } else if (auto* f = dynamic_cast<FreenectDepthModel*>(model.get())) {
    get("dcmos_emitter_distance", true, &f->dcmos_emitter_distance);
    get("reference_distance", true, &f->reference_distance);
    get("reference_pixel_size", true, &f->reference_pixel_size);
    get("const_shift", true, &f->const_shift);
    get("param_coeff", false, &f->param_coeff);
    get("shift_scale", false, &f->shift_scale);
  }
  std::string why;
  if (!model->Check(&why)) throw DataError({file}, why);
  return model;
}

}  // namespace depthgrasp
