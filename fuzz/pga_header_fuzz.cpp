// The PGA header decoder. Input: one byte choosing a golden (tests/data/golden/pga_*), then a
// header payload, framed with that golden's format version so that it passes the checksum. The
// header is inspected, then decoded with the golden's blocks and models.
#include <cstddef>
#include <cstdint>

#include "codec/pga_codec.h"
#include "fuzz_support.h"

using namespace mocarc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto& goldens = fuzz::goldens("pga");
  const fuzz::Golden& golden = goldens[data[0] % goldens.size()];
  const Bytes header =
      fuzz::reframe_like(golden.header, BlobKind::kPgaHeader, {data + 1, size - 1});
  (void)codec::PgaCodec::inspect(header);
  const codec::PgaCodec codec;
  const auto blocks = fuzz::block_refs_of(golden);
  const auto models = fuzz::model_refs_of(golden);
  auto decoded =
      fuzz::decode_parts(codec, golden, header, blocks, models, 0, golden.source->clip.frame_count);
  if (!decoded) fuzz::require(decoded.error().code == ErrorCode::kCorrupt, "bad bytes are corrupt");
  return 0;
}
