// The BVH reader on any bytes. Rejections say where ("fuzz.bvh:LINE:COL: ..."); a file it accepts
// holds a valid skeleton and a clip of the right size, and the writer's BVH of it reads back.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "io/bvh_reader.h"
#include "io/bvh_writer.h"

using namespace mocarc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto file = io::read_bvh(text, "fuzz.bvh");
  if (!file) {
    fuzz::require(file.error().code == ErrorCode::kInvalidInput, "a bad BVH is invalid input");
    fuzz::require(file.error().message.starts_with("fuzz.bvh:"), "a message says where");
    return 0;
  }
  const motion::Clip& clip = file->clip;
  fuzz::require(file->skeleton.validate().ok(), "an accepted skeleton is valid");
  fuzz::require(clip.joint_count == file->skeleton.joint_count(), "one rotation per joint");
  fuzz::require(clip.rotations.size() == clip.frame_count * clip.joint_count,
                "rotations fill the frames");
  fuzz::require(clip.translations.size() == clip.frame_count * clip.translated_joints.size(),
                "translations fill the frames");
  auto again = io::read_bvh(io::write_bvh(file->skeleton, clip), "again.bvh");
  fuzz::require(again.ok(), "the writer's BVH reads back");
  fuzz::require(again->skeleton.joint_count() == file->skeleton.joint_count() &&
                    again->clip.frame_count == clip.frame_count,
                "the writer's BVH has the same joints and frames");
  return 0;
}
