// store/libpq_library.h: libpq loads once, with every function the backend calls, and the calls
// reach the library (no server needed: a connection that cannot be made says why).
#include "store/libpq_library.h"

#include <gtest/gtest.h>

#include <string>

namespace mocarc::store {
namespace {

TEST(LibPq, LoadsOnceWithEveryFunction) {
  auto first = load_libpq();
  ASSERT_TRUE(first) << first.error().message;
  auto second = load_libpq();
  ASSERT_TRUE(second);
  EXPECT_EQ(*first, *second);
  const LibPq& pq = **first;
#define MOCARC_EXPECT_RESOLVED(name) EXPECT_NE(pq.name, nullptr) << #name;
  MOCARC_LIBPQ_FUNCTIONS(MOCARC_EXPECT_RESOLVED)
#undef MOCARC_EXPECT_RESOLVED
}

TEST(LibPq, CallsReachTheLibrary) {
  auto loaded = load_libpq();
  ASSERT_TRUE(loaded) << loaded.error().message;
  const LibPq& pq = **loaded;
  // A port no server listens on, on a socket directory that does not exist.
  const char* keywords[] = {"host", "port", "connect_timeout", nullptr};
  const char* values[] = {"/nonexistent-mocarc-socket-dir", "1", "1", nullptr};
  PGconn* conn = pq.PQconnectdbParams(keywords, values, 0);
  ASSERT_NE(conn, nullptr);
  EXPECT_EQ(pq.PQstatus(conn), CONNECTION_BAD);
  const std::string why = pq.PQerrorMessage(conn);
  EXPECT_NE(why.find("nonexistent-mocarc-socket-dir"), std::string::npos) << why;
  pq.PQfinish(conn);
}

}  // namespace
}  // namespace mocarc::store
