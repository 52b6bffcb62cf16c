// The reference codec's decoder. Input: one byte choosing what the rest replaces in the golden
// tests/data/golden/reference_v2 (0: the header, else block byte - 1), then that payload, framed
// with the golden's format version; the whole clip is decoded.
#include <cstddef>
#include <cstdint>

#include "codec/reference_codec.h"
#include "fuzz_support.h"

using namespace mocarc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const fuzz::Golden& golden = fuzz::goldens("reference").front();
  const ByteView payload(data + 1, size - 1);
  const std::size_t part = data[0] % (golden.blocks.size() + 1);
  Bytes header = golden.header;
  Bytes block;
  auto blocks = fuzz::block_refs_of(golden);
  if (part == 0) {
    header = fuzz::reframe_like(golden.header, BlobKind::kReferenceHeader, payload);
  } else {
    block = fuzz::reframe_like(golden.blocks[part - 1].payload, BlobKind::kReferenceBlock, payload);
    blocks[part - 1].payload = block;
  }
  const codec::ReferenceCodec codec;
  auto decoded =
      fuzz::decode_parts(codec, golden, header, blocks, {}, 0, golden.source->clip.frame_count);
  if (!decoded) fuzz::require(decoded.error().code == ErrorCode::kCorrupt, "bad bytes are corrupt");
  return 0;
}
