#include "codec/codec.h"

#include "codec/reference_codec.h"

namespace mocarc::codec {

std::unique_ptr<Codec> make_codec(std::string_view name) {
  if (name == "reference") return std::make_unique<ReferenceCodec>();
  return nullptr;
}

}  // namespace mocarc::codec
