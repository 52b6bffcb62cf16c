// The query of a request target (server/query_params.h).
#include "server/request_params.h"

#include <gtest/gtest.h>

namespace mocarc::server {
namespace {

TEST(QueryParams, SplitsAndDecodes) {
  const QueryParams none = parse_query("/clips");
  EXPECT_TRUE(none.empty());
  const QueryParams p = parse_query("/clips?name=cmu%2F*&limit=2&&x&empty=&a+b=c+d&bad=%zz%4");
  EXPECT_EQ(p.find("name")->second, "cmu/*");
  EXPECT_EQ(p.find("limit")->second, "2");
  EXPECT_EQ(p.find("x")->second, "");
  EXPECT_EQ(p.find("empty")->second, "");
  EXPECT_EQ(p.find("a b")->second, "c d");
  EXPECT_EQ(p.find("bad")->second, "%zz%4");  // kept as sent, for the route to report
  EXPECT_EQ(p.size(), 6u);
  const QueryParams twice = parse_query("/x?from=0&from=1&=v");
  EXPECT_EQ(twice.count("from"), 2u);
  EXPECT_EQ(twice.size(), 2u);
  EXPECT_EQ(parse_query("/x?a=1#frag").find("a")->second, "1");
  EXPECT_EQ(parse_query("/x?a=%00").find("a")->second, std::string(1, '\0'));
}

}  // namespace
}  // namespace mocarc::server
