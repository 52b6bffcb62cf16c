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

// A length as given on the command line: a number and an optional unit ("" for source units).
struct LengthSpec {
  double value = 0.0;
  std::string unit;

  // "0.5", "1cm", "2.5mm"; zero allowed only when `allow_zero`.
  static Result<LengthSpec> parse(std::string_view text, std::string_view what,
                                  bool allow_zero = false);
  // In the source's units ("" when not known: then a length with a unit is a usage error).
  Result<double> in_source_units(std::string_view source_units, std::string_view what) const;
  std::string describe() const;  // "1cm", "0.25"
};

// ACL's shell distance, the default of a tolerance's metric whenever the length unit is known.
inline constexpr double kDefaultShellCm = 3.0;
// The default tolerance on that shell: ACL's default precision, well below what shows.
inline constexpr double kDefaultShellToleranceCm = 0.01;

// A tolerance or distortion (or both) as given on the command line, before it is tied to a
// clip's units.
struct TargetSpec {
  codec::ErrorTargetKind kind = codec::ErrorTargetKind::kTolerance;
  double value = 0.01;
  std::string unit;  // "" for source units; only tolerances carry one
  // With a distortion target: a tolerance on every frame too (--tolerance beside it).
  std::optional<LengthSpec> tolerance_cap;
  // --shell-distance; when absent, ACL's 3 cm where the units are known, else joint positions.
  std::optional<LengthSpec> shell;
  // Neither --tolerance nor --target-distortion was given.
  bool is_default = false;

  // "0.5", "1cm", "2.5mm": a number with an optional unit suffix.
  static Result<TargetSpec> parse_tolerance(std::string_view text);
  static Result<TargetSpec> parse_distortion(std::string_view text);
  // From the --tolerance, --target-distortion and --shell-distance texts, any empty: the default
  // when the first two are. Both targets together hold both.
  static Result<TargetSpec> parse_options(std::string_view tolerance, std::string_view distortion,
                                          std::string_view shell_distance = {});

  // The target in the source's units, for a clip whose files are in `source_units` ("" when not
  // known; then a tolerance with a unit is a usage error). Units that were `detected` rather
  // than declared give the default shell only to a physical target (a tolerance with a unit, or
  // the default): a plain number stays a bound on joint positions in source units, as it was
  // before detection (docs/usage.md, "Units").
  Result<codec::ErrorTarget> resolve(std::string_view source_units, bool detected = false) const;
  std::string describe() const;
};

// The default when neither --tolerance nor --target-distortion is given: 0.01 source units on
// joint positions, or 0.01 cm on a 3 cm shell where the units are known (resolve).
TargetSpec default_target();

}  // namespace mocarc::service
