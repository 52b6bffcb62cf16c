// The ASF reader on any bytes, then the Acclaim layout of what it accepts and an AMC frame of
// zeros for that layout, so that every skeleton the reader lets through is built and posed.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_support.h"
#include "io/acclaim_layout.h"
#include "io/amc_reader.h"
#include "io/asf_reader.h"

using namespace mocarc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto asf = io::acclaim::read_asf(text, "fuzz.asf");
  if (!asf) {
    fuzz::require(asf.error().code == ErrorCode::kInvalidInput, "a bad ASF is invalid input");
    fuzz::require(asf.error().message.starts_with("fuzz.asf:"), "a message says where");
    return 0;
  }
  const io::acclaim::Layout layout = io::acclaim::build_layout(*asf);
  if (!layout.skeleton.validate()) return 0;
  // One frame naming the root and every bone with dofs, each value 0.
  std::string amc = ":FULLY-SPECIFIED\n:DEGREES\n1\n";
  for (const auto& [name, slot] : layout.amc_slot) {
    amc += name;
    for (std::size_t i = 0; i < layout.plans[slot].dofs.size(); ++i) amc += " 0";
    amc += '\n';
  }
  auto clip = io::acclaim::read_amc(amc, "zeros.amc", layout, asf->radians_per_unit);
  fuzz::require(clip.ok(), "a frame of zeros for every bone with dofs reads");
  fuzz::require(clip->frame_count == 1 &&
                    clip->rotations.size() == static_cast<std::size_t>(clip->joint_count),
                "one frame of rotations");
  for (const auto& q : clip->rotations)
    fuzz::require(std::abs(q.norm() - 1.0) < 1e-9, "rotations are unit quaternions");
  return 0;
}
