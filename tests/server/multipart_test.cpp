// multipart/form-data bodies (server/multipart.h): what curl -F and browsers send, and the
// malformed bodies refused with where.
#include "server/multipart.h"

#include <gtest/gtest.h>

namespace mocarc::server {
namespace {

TEST(Multipart, FindsTheBoundary) {
  EXPECT_EQ(multipart_boundary("multipart/form-data; boundary=abc"), "abc");
  EXPECT_EQ(multipart_boundary("Multipart/Form-Data;boundary=\"a b;c\""), "a b;c");
  EXPECT_FALSE(multipart_boundary("text/plain; boundary=abc"));
  EXPECT_FALSE(multipart_boundary("multipart/form-data"));
  EXPECT_FALSE(multipart_boundary("multipart/form-data; boundary="));
  EXPECT_FALSE(multipart_boundary("multipart/form-data; boundary=\"unclosed"));
  EXPECT_FALSE(multipart_boundary("multipart/form-data; boundary=" + std::string(71, 'x')));
}

TEST(Multipart, ParsesPartsWithNamesAndFiles) {
  const std::string body =
      "preamble\r\n--XX\r\n"
      "Content-Disposition: form-data; name=\"asf\"; filename=\"dog.asf\"\r\n"
      "Content-Type: application/octet-stream\r\n\r\n"
      ":version 1.10\r\nline two\r\n"
      "--XX\r\n"
      "content-disposition: form-data; name=amc\r\n\r\n"
      "1\n2\n\r\n"
      "--XX--\r\nepilogue";
  auto parts = parse_multipart(body, "XX");
  ASSERT_TRUE(parts) << parts.error().message;
  ASSERT_EQ(parts->size(), 2u);
  EXPECT_EQ((*parts)[0].name, "asf");
  EXPECT_EQ((*parts)[0].filename, "dog.asf");
  EXPECT_EQ((*parts)[0].data, ":version 1.10\r\nline two");
  EXPECT_EQ((*parts)[1].name, "amc");
  EXPECT_EQ((*parts)[1].filename, "");
  EXPECT_EQ((*parts)[1].data, "1\n2\n");
}

TEST(Multipart, MalformedBodiesAreErrorsThatSayWhere) {
  const char* cases[] = {
      "",
      "no boundary here",
      "--XX\r\n",
      "--XX\r\nContent-Disposition: form-data; name=\"a\"\r\n\r\nno end",
      "--XX\r\nContent-Type: text/plain\r\n\r\ndata\r\n--XX--",
      "--XX\r\nContent-Disposition: attachment; name=\"a\"\r\n\r\ndata\r\n--XX--",
      "--XX\r\nContent-Disposition: form-data\r\n\r\ndata\r\n--XX--",
      "--XX\r\nbroken header\r\n\r\ndata\r\n--XX--",
      "--XXjunk\r\n",
  };
  for (const char* body : cases) {
    auto parts = parse_multipart(body, "XX");
    ASSERT_FALSE(parts) << body;
    EXPECT_EQ(parts.error().code, ErrorCode::kInvalidInput);
    EXPECT_EQ(parts.error().message.rfind("multipart body, byte ", 0), 0u) << parts.error().message;
  }
}

}  // namespace
}  // namespace mocarc::server
