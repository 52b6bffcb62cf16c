// Content codings (server/compression.h): the choice from Accept-Encoding, and bodies that
// decode back to what was coded, whole or piece by piece.
#include "server/compression.h"

#include <gtest/gtest.h>

#include "support/http_client.h"

namespace mocarc::server {
namespace {

TEST(Compression, ChoosesFromAcceptEncodingForTextOnly) {
  EXPECT_EQ(choose_coding("gzip, deflate, br", "application/json"), ContentCoding::kBrotli);
  EXPECT_EQ(choose_coding("gzip", "text/csv; charset=utf-8"), ContentCoding::kGzip);
  EXPECT_EQ(choose_coding("br;q=0, gzip;q=0.5", "text/plain"), ContentCoding::kGzip);
  EXPECT_EQ(choose_coding("*", "text/plain"), ContentCoding::kBrotli);
  EXPECT_EQ(choose_coding("*, br;q=0", "text/plain"), ContentCoding::kGzip);
  EXPECT_EQ(choose_coding("gzip;q=0", "text/plain"), ContentCoding::kIdentity);
  EXPECT_EQ(choose_coding("identity", "text/plain"), ContentCoding::kIdentity);
  EXPECT_EQ(choose_coding("", "text/plain"), ContentCoding::kIdentity);
  EXPECT_EQ(choose_coding("gzip, br", "application/octet-stream"), ContentCoding::kIdentity);
  EXPECT_EQ(coding_name(ContentCoding::kBrotli), "br");
  EXPECT_EQ(coding_name(ContentCoding::kGzip), "gzip");
}

TEST(Compression, BodiesDecodeToWhatWasCoded) {
  std::string text;
  for (int i = 0; i < 20000; ++i) text += std::to_string(i * 0.125) + ",";
  const std::string gz = compress(text, ContentCoding::kGzip);
  const std::string br = compress(text, ContentCoding::kBrotli);
  EXPECT_LT(gz.size(), text.size() / 2);
  EXPECT_LT(br.size(), text.size() / 2);
  EXPECT_EQ(test::gunzip(gz), text);
  EXPECT_EQ(test::unbrotli(br), text);
  EXPECT_EQ(test::gunzip(compress("", ContentCoding::kGzip)), "");
  for (ContentCoding coding : {ContentCoding::kGzip, ContentCoding::kBrotli}) {
    auto coder = Compressor::make(coding);
    std::string out;
    for (std::size_t at = 0; at < text.size(); at += 7777)
      coder->append(text.substr(at, 7777), out);
    coder->finish(out);
    EXPECT_EQ(coding == ContentCoding::kGzip ? test::gunzip(out) : test::unbrotli(out), text);
  }
  EXPECT_EQ(Compressor::make(ContentCoding::kIdentity), nullptr);
}

}  // namespace
}  // namespace mocarc::server
