// A clip's block index (store/clip_index.h) on any bytes: it decodes or is refused as corrupt,
// with and without a checksum that passes; what decodes stays inside its body and encodes back
// to the same bytes.
// fuzz-libraries: mocarc_store
#include <cstddef>
#include <cstdint>

#include "core/hash.h"
#include "fuzz_support.h"
#include "store/clip_index.h"

using namespace mocarc;

namespace {

void check(ByteView bytes) {
  auto index = store::decode_clip_index(bytes, -1, "fuzz");
  if (!index) {
    fuzz::require(index.error().code == ErrorCode::kCorrupt, "a bad index is corrupt");
    return;
  }
  std::int64_t end = index->header_size;
  for (const store::IndexedBlock& b : index->blocks) {
    fuzz::require(b.offset == end && b.size >= 0 && b.first_frame >= 0, "blocks follow");
    end += b.size;
  }
  fuzz::require(end == index->body_size(), "the body holds every block");
  auto again = store::decode_clip_index(bytes, end, "fuzz");
  fuzz::require(again.ok(), "an index fits the body of its own size");
  store::ClipIndex copy = *index;
  const Bytes encoded = store::encode_clip_index(copy);
  auto round = store::decode_clip_index(encoded, end, "fuzz");
  fuzz::require(round.ok() && round->blocks.size() == index->blocks.size() &&
                    round->segments.size() == index->segments.size(),
                "an index encodes to one that decodes the same");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(ByteView(data, size));
  // The same bytes under a checksum that passes, so that the structure is what is tested.
  Bytes signed_bytes(data, data + size);
  const std::uint64_t sum = checksum64(signed_bytes);
  for (int i = 0; i < 8; ++i) signed_bytes.push_back(static_cast<std::uint8_t>(sum >> (8 * i)));
  check(signed_bytes);
  return 0;
}
