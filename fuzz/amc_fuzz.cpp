// The AMC reader on any bytes, against the layout of a real ASF (tests/data/fixtures/hdm05_dg.asf).
// Rejections say where; an accepted motion holds finite unit rotations for every frame.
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

namespace {

struct Fixture {
  std::string asf_text;
  io::acclaim::AsfSkeleton asf;
  io::acclaim::Layout layout;
};

const Fixture& fixture() {
  static const Fixture* f = [] {
    auto* built = new Fixture;
    built->asf_text = fuzz::data_text("fixtures/hdm05_dg.asf");
    auto asf = io::acclaim::read_asf(built->asf_text, "hdm05_dg.asf");
    fuzz::require(asf.ok(), "the fixture ASF reads");
    built->asf = std::move(*asf);
    built->layout = io::acclaim::build_layout(built->asf);
    return built;
  }();
  return *f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Fixture& f = fixture();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto clip = io::acclaim::read_amc(text, "fuzz.amc", f.layout, f.asf.radians_per_unit);
  if (!clip) {
    fuzz::require(clip.error().code == ErrorCode::kInvalidInput, "a bad AMC is invalid input");
    fuzz::require(clip.error().message.starts_with("fuzz.amc:"), "a message says where");
    return 0;
  }
  fuzz::require(clip->frame_count > 0, "an accepted AMC holds a frame");
  fuzz::require(clip->rotations.size() == clip->frame_count * clip->joint_count,
                "rotations fill the frames");
  fuzz::require(clip->translations.size() == clip->frame_count * clip->translated_joints.size(),
                "translations fill the frames");
  for (const auto& q : clip->rotations)
    fuzz::require(std::isfinite(q.w()) && std::abs(q.norm() - 1.0) < 1e-9,
                  "rotations are finite unit quaternions");
  return 0;
}
