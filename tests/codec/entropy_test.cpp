#include "codec/entropy.h"

#include <gtest/gtest.h>
#include <zstd.h>

#include <random>

namespace mocarc::codec {
namespace {

Bytes sample_bytes(std::size_t n) {
  std::mt19937 rng(7);
  Bytes out(n);
  // Runs of small values: compressible, like residual varints.
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>((i / 16) % 5 + rng() % 3);
  return out;
}

TEST(Zstd, RoundTripsAndShrinksCompressibleData) {
  const Bytes data = sample_bytes(10000);
  const Bytes packed = zstd_compress(data);
  EXPECT_LT(packed.size(), data.size() / 2);
  Result<Bytes> unpacked = zstd_decompress(packed, data.size(), "test");
  ASSERT_TRUE(unpacked.ok()) << unpacked.error().message;
  EXPECT_EQ(*unpacked, data);
}

TEST(Zstd, RoundTripsEmptyInputAtEveryLevel) {
  for (int level : {-5, 1, 3, 19, 22, 99}) {
    const Bytes packed = zstd_compress(ByteView(), level);
    Result<Bytes> unpacked = zstd_decompress(packed, 0, "empty");
    ASSERT_TRUE(unpacked.ok()) << "level " << level << ": " << unpacked.error().message;
    EXPECT_TRUE(unpacked->empty());
  }
}

TEST(Zstd, RefusesAFrameLargerThanTheCap) {
  const Bytes data = sample_bytes(5000);
  Result<Bytes> r = zstd_decompress(zstd_compress(data), 4999, "block 3 residuals");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_EQ(r.error().message,
            "block 3 residuals: zstd frame declares 5000 bytes, over the cap of 4999");
}

TEST(Zstd, RefusesAFrameWithoutDeclaredSize) {
  const Bytes data = sample_bytes(1000);
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 0);
  Bytes packed(ZSTD_compressBound(data.size()));
  ZSTD_outBuffer out{packed.data(), packed.size(), 0};
  ZSTD_inBuffer in{data.data(), data.size(), 0};
  ASSERT_EQ(ZSTD_compressStream2(cctx, &out, &in, ZSTD_e_end), 0u);
  ZSTD_freeCCtx(cctx);
  packed.resize(out.pos);
  Result<Bytes> r = zstd_decompress(packed, 1 << 20, "x");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(r.error().message.find("does not declare"), std::string::npos) << r.error().message;
}

TEST(Zstd, RejectsGarbageTruncationAndTrailingBytes) {
  const Bytes data = sample_bytes(3000);
  const Bytes packed = zstd_compress(data);
  for (std::size_t n = 0; n < packed.size(); ++n) {
    Result<Bytes> r = zstd_decompress(ByteView(packed.data(), n), data.size(), "t");
    ASSERT_FALSE(r.ok()) << "truncated to " << n;
    EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
  }
  Bytes trailing = packed;
  trailing.push_back(0);
  Result<Bytes> t = zstd_decompress(trailing, data.size(), "t");
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().message, "t: 1 bytes follow the zstd frame");

  const Bytes garbage = {'n', 'o', 't', ' ', 'z', 's', 't', 'd', 0, 1, 2, 3};
  Result<Bytes> g = zstd_decompress(garbage, 100, "g");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::kCorrupt);
}

TEST(Zstd, FlippedBytesNeverCrashAndNeverExceedTheCap) {
  const Bytes data = sample_bytes(2000);
  const Bytes packed = zstd_compress(data);
  for (std::size_t i = 0; i < packed.size(); ++i) {
    for (std::uint8_t mask : {0x01, 0x80, 0xff}) {
      Bytes bad = packed;
      bad[i] ^= mask;
      Result<Bytes> r = zstd_decompress(bad, data.size(), "f");
      if (r.ok()) {
        EXPECT_LE(r->size(), data.size());
      } else {
        EXPECT_EQ(r.error().code, ErrorCode::kCorrupt);
      }
    }
  }
}

}  // namespace
}  // namespace mocarc::codec
