#include "codec/codec.h"

#include "codec/pga_codec.h"
#include "codec/reference_codec.h"

namespace mocarc::codec {

std::unique_ptr<Codec> make_codec(std::string_view name) {
  if (name == "reference") return std::make_unique<ReferenceCodec>();
  if (name == "pga") return std::make_unique<PgaCodec>();
  return nullptr;
}

std::vector<BlockRef> block_refs(const EncodedClip& clip) {
  std::vector<BlockRef> refs;
  refs.reserve(clip.blocks.size());
  for (const auto& b : clip.blocks)
    refs.push_back({b.stream, b.first_frame, b.frame_count, b.payload});
  return refs;
}

std::vector<ModelRef> model_refs(const EncodedClip& clip) {
  std::vector<ModelRef> refs;
  refs.reserve(clip.models.size());
  for (const auto& m : clip.models) refs.push_back({m.content_hash, m.payload});
  return refs;
}

}  // namespace mocarc::codec
