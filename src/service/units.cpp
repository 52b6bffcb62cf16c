#include "service/units.h"

#include <charconv>
#include <cmath>

namespace mocarc::service {

std::optional<double> centimetres_per_unit(std::string_view unit) {
  if (unit == "cm") return 1.0;
  if (unit == "mm") return 0.1;
  if (unit == "m") return 100.0;
  if (unit == "in") return 2.54;
  if (unit == "cmu") return 2.54 / 0.45;
  return std::nullopt;
}

namespace {

Result<double> parse_positive(std::string_view text, std::string_view what,
                              std::string_view& rest) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || !std::isfinite(value) || value <= 0.0) {
    return make_error(ErrorCode::kUsage,
                      std::string(what) + " '" + std::string(text) + "' is not a positive number");
  }
  rest = std::string_view(end, text.data() + text.size() - end);
  return value;
}

}  // namespace

Result<TargetSpec> TargetSpec::parse_tolerance(std::string_view text) {
  std::string_view unit;
  auto value = parse_positive(text, "tolerance", unit);
  if (!value) return value.error();
  if (!unit.empty() && !centimetres_per_unit(unit)) {
    return make_error(ErrorCode::kUsage, "tolerance '" + std::string(text) + "': unknown unit '" +
                                             std::string(unit) + "' (use cm, mm, m, in or cmu)");
  }
  return TargetSpec{codec::ErrorTargetKind::kTolerance, *value, std::string(unit)};
}

Result<TargetSpec> TargetSpec::parse_distortion(std::string_view text) {
  std::string_view rest;
  auto value = parse_positive(text, "target distortion", rest);
  if (!value) return value.error();
  if (!rest.empty() || *value > 100.0) {
    return make_error(ErrorCode::kUsage,
                      "target distortion '" + std::string(text) + "' must be a number in (0, 100]");
  }
  return TargetSpec{codec::ErrorTargetKind::kDistortion, *value, ""};
}

Result<TargetSpec> TargetSpec::parse_options(std::string_view tolerance,
                                             std::string_view distortion) {
  if (!tolerance.empty() && !distortion.empty()) {
    return make_error(ErrorCode::kUsage, "give --tolerance or --target-distortion, not both");
  }
  if (!tolerance.empty()) return parse_tolerance(tolerance);
  if (!distortion.empty()) return parse_distortion(distortion);
  return default_target();
}

Result<codec::ErrorTarget> TargetSpec::resolve(std::string_view source_units) const {
  codec::ErrorTarget target{kind, value};
  if (kind == codec::ErrorTargetKind::kTolerance && !unit.empty()) {
    if (source_units.empty()) {
      return make_error(ErrorCode::kUsage, "tolerance " + describe() +
                                               " has a unit but the files' units are not declared "
                                               "(give --units, or a plain number in source units)");
    }
    target.value = value * *centimetres_per_unit(unit) / *centimetres_per_unit(source_units);
  }
  if (Status st = target.validate(); !st) return st.error();
  return target;
}

std::string TargetSpec::describe() const {
  char text[64];
  std::snprintf(text, sizeof text, "%g", value);
  if (kind == codec::ErrorTargetKind::kDistortion) return std::string("d ") + text;
  return std::string(text) + unit;
}

TargetSpec default_target() { return TargetSpec{codec::ErrorTargetKind::kTolerance, 0.01, ""}; }

}  // namespace mocarc::service
