#include "codec/codec.h"

#include "codec/pga_codec.h"
#include "codec/reference_codec.h"

namespace mocarc::codec {

std::unique_ptr<Codec> make_codec(std::string_view name) {
  if (name == "reference") return std::make_unique<ReferenceCodec>();
  if (name == "pga") return std::make_unique<PgaCodec>();
  return nullptr;
}

}  // namespace mocarc::codec
