#include "server/etag.h"

#include <gtest/gtest.h>

namespace mocarc::server {
namespace {

TEST(ContentEtag, IsAQuotedHashThatChangesWithTheContent) {
  const std::string a = content_etag("console.log(1);");
  EXPECT_EQ(a.size(), 18u);
  EXPECT_EQ(a.front(), '"');
  EXPECT_EQ(a.back(), '"');
  EXPECT_EQ(a, content_etag("console.log(1);"));
  EXPECT_NE(a, content_etag("console.log(2);"));
}

TEST(EtagMatches, ReadsListsStarsAndWeakTags) {
  EXPECT_TRUE(etag_matches("\"abc\"", "\"abc\""));
  EXPECT_TRUE(etag_matches("W/\"abc\"", "\"abc\""));
  EXPECT_TRUE(etag_matches("\"abc\"", "W/\"abc\""));
  EXPECT_TRUE(etag_matches("\"x\", \t\"abc\" ", "\"abc\""));
  EXPECT_TRUE(etag_matches("*", "\"abc\""));
  EXPECT_FALSE(etag_matches("\"abcd\"", "\"abc\""));
  EXPECT_FALSE(etag_matches("abc", "\"abc\""));
  EXPECT_FALSE(etag_matches(",", "\"abc\""));
}

}  // namespace
}  // namespace mocarc::server
