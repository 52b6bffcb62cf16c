// AMC reader: the Acclaim motion file, read against the layout of its ASF. Private to io/:
// read_asf_amc (io/asf_amc_reader.h) is the public entry.
//
// Conventions, and why:
// - The AMC has no frame time: 1/120 s, the rate of both CMU and HDM05 captures.
// - The `:DEGREES` / `:RADIANS` marker governs the AMC's angles (the ASF unit when it has none).
// - Root translations are absolute positions (the ASF `position` is the rest value, kept for
//   axes the root `order` does not animate); lengths stay in the file's units.
// - Every bone with dofs must have one line in every frame; frame numbers rise by one from
//   whatever the first is.
#pragma once

#include <string_view>

#include "core/error.h"
#include "io/acclaim_layout.h"
#include "motion/clip.h"

namespace mocarc::io::acclaim {

inline constexpr double kAmcFrameTimeS = 1.0 / 120.0;

// `file_name` is used only in messages; `radians_per_unit` is the ASF's angle unit.
Result<motion::Clip> read_amc(std::string_view text, std::string_view file_name,
                              const Layout& layout, double radians_per_unit);

}  // namespace mocarc::io::acclaim
