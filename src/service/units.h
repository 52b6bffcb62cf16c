// Length units: BVH carries none, so ingest may declare them (--units) and a tolerance may then
// carry a unit ("1cm"). A plain number is always in the source's units.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "codec/error_target.h"
#include "core/error.h"

namespace mocarc::service {

// Centimetres per unit of a declared unit name ("cm", "mm", "m", "in", "cmu": CMU ASF units,
// 1 unit = 2.54 / 0.45 cm); nullopt for an unknown name.
std::optional<double> centimetres_per_unit(std::string_view unit);

// A tolerance or distortion as given on the command line, before it is tied to a clip's units.
struct TargetSpec {
  codec::ErrorTargetKind kind = codec::ErrorTargetKind::kTolerance;
  double value = 0.01;
  std::string unit;  // "" for source units; only tolerances carry one

  // "0.5", "1cm", "2.5mm": a number with an optional unit suffix.
  static Result<TargetSpec> parse_tolerance(std::string_view text);
  static Result<TargetSpec> parse_distortion(std::string_view text);
  // From the --tolerance and --target-distortion texts, either empty: the default when both are.
  static Result<TargetSpec> parse_options(std::string_view tolerance, std::string_view distortion);

  // The target in the source's units, for a clip whose files are in `source_units` ("" when not
  // declared; then a tolerance with a unit is a usage error).
  Result<codec::ErrorTarget> resolve(std::string_view source_units) const;
  std::string describe() const;
};

// The default when neither --tolerance nor --target-distortion is given.
TargetSpec default_target();

}  // namespace mocarc::service
