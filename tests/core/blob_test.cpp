#include "core/blob.h"

#include <gtest/gtest.h>

#include "core/bytes.h"

namespace mocarc {
namespace {

TEST(Blob, FramesAndOpens) {
  const Bytes payload = {1, 2, 3, 4, 5};
  const Bytes blob = frame_blob(BlobKind::kReferenceBlock, 1, payload);
  ASSERT_EQ(blob.size(), kBlobHeaderBytes + payload.size());
  auto opened = open_blob(blob, BlobKind::kReferenceBlock, 1, "block");
  ASSERT_TRUE(opened.ok()) << opened.error().message;
  EXPECT_EQ(opened->format_version, 1);
  EXPECT_EQ(Bytes(opened->payload.begin(), opened->payload.end()), payload);
}

TEST(Blob, RejectsEveryFlippedByteAndTruncation) {
  const Bytes blob = frame_blob(BlobKind::kReferenceBlock, 1, Bytes{9, 8, 7});
  for (std::size_t i = 0; i < blob.size(); ++i) {
    Bytes bad = blob;
    bad[i] ^= 0x01;
    auto r = open_blob(bad, BlobKind::kReferenceBlock, 1, "block");
    ASSERT_FALSE(r.ok()) << "byte " << i;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  }
  for (std::size_t n = 0; n < blob.size(); ++n) {
    EXPECT_FALSE(open_blob(ByteView(blob.data(), n), BlobKind::kReferenceBlock, 1, "block").ok());
  }
}

TEST(Blob, MessagesSayWhat) {
  const Bytes blob = frame_blob(BlobKind::kReferenceBlock, 2, Bytes{1});
  auto newer = open_blob(blob, BlobKind::kReferenceBlock, 1, "clip 7 block 3");
  ASSERT_FALSE(newer.ok());
  EXPECT_EQ(newer.error().message,
            "clip 7 block 3: format version 2 is not supported (this build reads up to 1)");
  auto kind = open_blob(blob, BlobKind::kSkeleton, 2, "skeleton");
  ASSERT_FALSE(kind.ok());
  EXPECT_NE(kind.error().message.find("blob kind 3, expected 1"), std::string::npos);
}

}  // namespace
}  // namespace mocarc
