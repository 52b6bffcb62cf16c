#include "codec/multiplier_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

namespace mocarc::codec {
namespace {

// The multipliers a search tries when every multiplier up to `largest` passes.
std::vector<double> tried(const MultiplierSchedule& schedule, double largest,
                          std::optional<double>* found = nullptr) {
  std::vector<double> out;
  const std::optional<double> m = search_multiplier(schedule, [&](double v) {
    out.push_back(v);
    return v <= largest;
  });
  if (found) *found = m;
  return out;
}

TEST(MultiplierSearch, DoublesUntilAMissThenBisects) {
  std::optional<double> found;
  const std::vector<double> t = tried({24, 12, 2, false}, 5.0, &found);
  // 1, 2, 4 pass, 8 misses; then sqrt(4 * 8) = 5.66 misses, sqrt(4 * 5.66) = 4.76 passes.
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t[0], 1.0);
  EXPECT_EQ(t[3], 8.0);
  EXPECT_EQ(t[4], std::sqrt(4.0 * 8.0));
  EXPECT_EQ(t[5], std::sqrt(4.0 * t[4]));
  EXPECT_EQ(found, t[5]);
}

TEST(MultiplierSearch, StopsDoublingAtTheCapWithoutBisecting) {
  std::optional<double> found;
  const std::vector<double> t = tried({3, 12, 5, false}, 1e9, &found);
  EXPECT_EQ(t, (std::vector<double>{1.0, 2.0, 4.0, 8.0}));
  EXPECT_EQ(found, 8.0);
}

TEST(MultiplierSearch, HalvesWhenOneMisses) {
  std::optional<double> found;
  // Kept as found by halving.
  EXPECT_EQ(tried({24, 12, 5, false}, 0.3, &found), (std::vector<double>{1.0, 0.5, 0.25}));
  EXPECT_EQ(found, 0.25);
  // Or bisected between the pass and the last miss.
  const std::vector<double> t = tried({24, 12, 1, true}, 0.3, &found);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[3], std::sqrt(0.25 * 0.5));
  EXPECT_EQ(found, 0.25);  // sqrt(1/8) = 0.35 misses
}

TEST(MultiplierSearch, NothingWhenEveryHalvingMisses) {
  std::optional<double> found = 1.0;
  EXPECT_EQ(tried({24, 3, 5, true}, 0.0, &found).size(), 4u);
  EXPECT_FALSE(found);
}

}  // namespace
}  // namespace mocarc::codec
