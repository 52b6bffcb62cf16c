// Blob framing (core/blob.h) and the skeleton blob (motion/skeleton.h) on any bytes: opened as
// every kind; framed and opened again, the payload comes back whole; and a skeleton blob, framed
// so that the checksum passes, either deserialises to a valid skeleton or is refused.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "core/blob.h"
#include "fuzz_support.h"
#include "motion/skeleton.h"

using namespace mocarc;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const ByteView bytes(data, size);
  for (std::uint16_t kind = 1; kind <= 6; ++kind) {
    auto opened = open_blob(bytes, static_cast<BlobKind>(kind), 6, "fuzz blob");
    if (opened) {
      fuzz::require(opened->payload.size() + kBlobHeaderBytes == size, "the payload is the rest");
    } else {
      fuzz::require(opened.error().code == ErrorCode::kCorrupt, "bad bytes are corrupt");
    }
  }
  const std::uint16_t version = size > 0 ? static_cast<std::uint16_t>(1 + data[0] % 6) : 1;
  const Bytes framed = frame_blob(BlobKind::kPgaBlock, version, bytes);
  auto reopened = open_blob(framed, BlobKind::kPgaBlock, 6, "framed");
  fuzz::require(reopened.ok() && reopened->format_version == version &&
                    std::equal(reopened->payload.begin(), reopened->payload.end(), bytes.begin(),
                               bytes.end()),
                "a framed payload opens to itself");

  (void)motion::Skeleton::deserialize(bytes);
  auto skeleton = motion::Skeleton::deserialize(frame_blob(BlobKind::kSkeleton, 1, bytes));
  if (skeleton) {
    fuzz::require(skeleton->validate().ok(), "a stored skeleton that opens is valid");
    auto again = motion::Skeleton::deserialize(skeleton->serialize());
    fuzz::require(again.ok() && *again == *skeleton, "a skeleton serialises to itself");
  }
  return 0;
}
