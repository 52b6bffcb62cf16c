#include "service/units.h"

#include <charconv>
#include <cmath>
#include <cstdio>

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

Result<LengthSpec> LengthSpec::parse(std::string_view text, std::string_view what,
                                     bool allow_zero) {
  std::string_view unit;
  auto value = parse_positive(text, what, unit);
  if (!value && allow_zero) {
    double zero = -1.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), zero);
    if (ec == std::errc() && zero == 0.0) {
      value = 0.0;
      unit = std::string_view(end, text.data() + text.size() - end);
    }
  }
  if (!value) return value.error();
  if (!unit.empty() && !centimetres_per_unit(unit)) {
    return make_error(ErrorCode::kUsage, std::string(what) + " '" + std::string(text) +
                                             "': unknown unit '" + std::string(unit) +
                                             "' (use cm, mm, m, in or cmu)");
  }
  return LengthSpec{*value, std::string(unit)};
}

Result<double> LengthSpec::in_source_units(std::string_view source_units,
                                           std::string_view what) const {
  if (unit.empty()) return value;
  if (source_units.empty()) {
    return make_error(ErrorCode::kUsage, std::string(what) + " " + describe() +
                                             " has a unit but the files' units are not declared "
                                             "(give --units, or a plain number in source units)");
  }
  return value * *centimetres_per_unit(unit) / *centimetres_per_unit(source_units);
}

std::string LengthSpec::describe() const {
  char text[64];
  std::snprintf(text, sizeof text, "%g", value);
  return text + unit;
}

Result<TargetSpec> TargetSpec::parse_tolerance(std::string_view text) {
  auto length = LengthSpec::parse(text, "tolerance");
  if (!length) return length.error();
  TargetSpec spec;
  spec.value = length->value;
  spec.unit = length->unit;
  return spec;
}

Result<TargetSpec> TargetSpec::parse_distortion(std::string_view text) {
  std::string_view rest;
  auto value = parse_positive(text, "target distortion", rest);
  if (!value) return value.error();
  if (!rest.empty() || *value > 100.0) {
    return make_error(ErrorCode::kUsage,
                      "target distortion '" + std::string(text) + "' must be a number in (0, 100]");
  }
  TargetSpec spec;
  spec.kind = codec::ErrorTargetKind::kDistortion;
  spec.value = *value;
  return spec;
}

Result<TargetSpec> TargetSpec::parse_options(std::string_view tolerance,
                                             std::string_view distortion,
                                             std::string_view shell_distance) {
  Result<TargetSpec> spec = default_target();
  if (!distortion.empty()) {
    spec = parse_distortion(distortion);
    if (spec && !tolerance.empty()) {
      auto cap = LengthSpec::parse(tolerance, "tolerance");
      if (!cap) return cap.error();
      spec->tolerance_cap = *cap;
    }
  } else if (!tolerance.empty()) {
    spec = parse_tolerance(tolerance);
  }
  if (!spec) return spec.error();
  if (!shell_distance.empty()) {
    auto shell = LengthSpec::parse(shell_distance, "shell distance", /*allow_zero=*/true);
    if (!shell) return shell.error();
    spec->shell = *shell;
  }
  return spec;
}

Result<codec::ErrorTarget> TargetSpec::resolve(std::string_view source_units, bool detected) const {
  codec::ErrorTarget target;
  target.kind = kind;
  target.value = value;
  const bool units_known = !source_units.empty();
  const bool physical =
      is_default || !unit.empty() ||
      (kind != codec::ErrorTargetKind::kTolerance && tolerance_cap && !tolerance_cap->unit.empty());
  if (kind == codec::ErrorTargetKind::kTolerance) {
    if (is_default && units_known) {
      target.value = kDefaultShellToleranceCm / *centimetres_per_unit(source_units);
    } else {
      auto t = LengthSpec{value, unit}.in_source_units(source_units, "tolerance");
      if (!t) return t.error();
      target.value = *t;
    }
  } else if (tolerance_cap) {
    auto t = tolerance_cap->in_source_units(source_units, "tolerance");
    if (!t) return t.error();
    target.tolerance_cap = *t;
  }
  if (shell) {
    auto s = shell->in_source_units(source_units, "shell distance");
    if (!s) return s.error();
    target.shell_distance = *s;
  } else if (units_known && (!detected || physical)) {
    target.shell_distance = kDefaultShellCm / *centimetres_per_unit(source_units);
  }
  // The shell is the metric of a tolerance; a distortion alone has none.
  if (target.frame_tolerance() <= 0.0) target.shell_distance = 0.0;
  if (Status st = target.validate(); !st) return st.error();
  return target;
}

std::string TargetSpec::describe() const {
  char text[64];
  std::snprintf(text, sizeof text, "%g", value);
  std::string out = kind == codec::ErrorTargetKind::kDistortion ? std::string("d ") + text
                                                                : std::string(text) + unit;
  if (tolerance_cap) out += " and tolerance " + tolerance_cap->describe();
  if (shell) out += " shell " + shell->describe();
  return out;
}

TargetSpec default_target() {
  TargetSpec spec;
  spec.is_default = true;
  return spec;
}

}  // namespace mocarc::service
