// Options checks in one form, after Ceres' OPTION_GT and COLMAP's CHECK_OPTION_*:
// the first broken rule is reported as "struct.field = value: rule".
//
//   OptionCheck c("kalman", error);
//   c.Gt("accel_noise", accel_noise, 0).Ge("max_coast_s", max_coast_s, 0);
//   return c.ok();
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>

namespace depthgrasp {

class OptionCheck {
 public:
  // `scope` prefixes every field ("kalman" gives "kalman.gate_m"); may be empty.
  OptionCheck(std::string scope, std::string* error) : scope_(std::move(scope)), error_(error) {}

  template <class T>
  OptionCheck& Gt(const char* field, T value, T bound) {
    return That(value > bound, field, value, "must be > " + Text(bound));
  }
  template <class T>
  OptionCheck& Ge(const char* field, T value, T bound) {
    return That(value >= bound, field, value, "must be >= " + Text(bound));
  }
  template <class T>
  OptionCheck& Finite(const char* field, T value) {
    return That(std::isfinite(static_cast<double>(value)), field, value, "must be finite");
  }
  // A string or path option that must be given.
  OptionCheck& Required(const char* field, const std::string& value) {
    return That(!value.empty(), field, value, "required");
  }
  // Any other rule: `ok` holds it, `rule` says it.
  template <class T>
  OptionCheck& That(bool ok, const char* field, const T& value, const std::string& rule) {
    if (ok || failed_) return *this;
    failed_ = true;
    if (error_)
      *error_ = (scope_.empty() ? "" : scope_ + ".") + field + " = " + Text(value) + ": " + rule;
    return *this;
  }
  // Folds in a nested struct's Check() (which wrote its own message).
  OptionCheck& Nested(bool nested_ok) {
    if (!nested_ok) failed_ = true;
    return *this;
  }

  bool ok() const { return !failed_; }

  static std::string Text(const std::string& v) { return "'" + v + "'"; }
  static std::string Text(const char* v) { return Text(std::string(v)); }
  static std::string Text(bool v) { return v ? "true" : "false"; }
  template <class T>
  static std::string Text(T v) {
    if constexpr (std::is_integral_v<T>) {
      return std::to_string(v);
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", static_cast<double>(v));
      return buf;
    }
  }

 private:
  std::string scope_;
  std::string* error_;
  bool failed_ = false;
};

}  // namespace depthgrasp
