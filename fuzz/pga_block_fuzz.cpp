// The PGA block decoder. Input: one byte choosing a golden (tests/data/golden/pga_*), one byte
// choosing its block, then a block payload that replaces that block's, framed with the golden's
// format version. The block is split by stream, then its frames decoded with the golden's header.
#include <cstddef>
#include <cstdint>

#include "codec/pga_codec.h"
#include "fuzz_support.h"

using namespace mocarc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const auto& goldens = fuzz::goldens("pga");
  const fuzz::Golden& golden = goldens[data[0] % goldens.size()];
  const std::size_t index = data[1] % golden.blocks.size();
  const codec::EncodedBlock& original = golden.blocks[index];
  const Bytes block =
      fuzz::reframe_like(original.payload, BlobKind::kPgaBlock, {data + 2, size - 2});
  (void)codec::PgaCodec::block_stream_bytes(block);
  auto blocks = fuzz::block_refs_of(golden);
  blocks[index].payload = block;
  const auto models = fuzz::model_refs_of(golden);
  const codec::PgaCodec codec;
  auto decoded = fuzz::decode_parts(codec, golden, golden.header, blocks, models,
                                    original.first_frame, original.frame_count);
  if (!decoded) fuzz::require(decoded.error().code == ErrorCode::kCorrupt, "bad bytes are corrupt");
  return 0;
}
