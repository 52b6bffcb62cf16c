#include "codec/modelled_symbols.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "codec/entropy.h"
#include "codec/symbol_coding.h"
#include "core/bytes.h"

namespace mocarc::codec {
namespace {

// A two-level plan over n symbols: the first half "coarse" (kind 0), the second half details
// (kind 1) whose parent is the coarse symbol at half their position.
SymbolPlan two_level_plan(std::size_t n) {
  const auto half = static_cast<std::uint32_t>(n / 2);
  SymbolRun coarse;
  coarse.count = half;
  SymbolRun details;
  details.first = half;
  details.count = static_cast<std::uint32_t>(n) - half;
  details.kind = 1;
  details.parent_first = 0;
  details.parent_count = half;
  SymbolPlan plan;
  plan.add(coarse);
  plan.add(details);
  return plan;
}

// Mostly zeros, with clusters of small values and a few large ones: pyramid details.
std::vector<std::int32_t> detail_like(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::int32_t> s(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (rng() % 10 == 0 || (i > 0 && s[i - 1] != 0 && rng() % 2 == 0))
      s[i] = static_cast<std::int32_t>(rng() % 7) - 3;
    if (rng() % 500 == 0) s[i] = static_cast<std::int32_t>(rng() % 100000) - 50000;
  }
  return s;
}

Bytes zstd_of_varints(const std::vector<std::int32_t>& s) {
  ByteWriter w;
  for (std::int32_t v : s) w.svarint(v);
  return zstd_compress(w.buffer(), 19);
}

TEST(ModelledSymbols, RoundTripsAndBeatsZstdOnDetailLikeSymbols) {
  const std::size_t n = 20000;
  const std::vector<std::int32_t> symbols = detail_like(n, 1);
  const SymbolPlan plan = two_level_plan(n);
  const Bytes coded = encode_modelled(symbols, plan);
  std::vector<std::int32_t> back;
  ASSERT_TRUE(decode_modelled(coded, plan, back, "test").ok());
  EXPECT_EQ(back, symbols);
  EXPECT_LT(coded.size(), zstd_of_varints(symbols).size());
}

// The code counts each component's share of nonzero symbols: where one component rarely moves
// and another often does, telling them apart codes smaller, and both plans round trip. Each
// symbol is a run of its own, so neither a previous symbol nor a parent tells them apart.
TEST(ModelledSymbols, LearnsEachComponentsActivity) {
  std::mt19937 rng(3);
  std::vector<std::int32_t> symbols(12000, 0);
  for (std::size_t i = 0; i < symbols.size(); ++i) {
    const bool busy = i % 2 == 1;
    if (rng() % 100 < (busy ? 60u : 2u)) symbols[i] = static_cast<std::int32_t>(rng() % 9) - 4;
  }
  std::size_t sizes[2] = {0, 0};
  for (int apart = 0; apart < 2; ++apart) {
    SymbolPlan plan;
    for (std::uint32_t i = 0; i < symbols.size(); ++i) {
      SymbolRun run;
      run.first = i;
      run.count = 1;
      if (apart) run.component = static_cast<std::int32_t>(i % 2);
      plan.add(run);
    }
    const Bytes coded = encode_modelled(symbols, plan);
    std::vector<std::int32_t> back;
    ASSERT_TRUE(decode_modelled(coded, plan, back, "test").ok());
    EXPECT_EQ(back, symbols);
    sizes[apart] = coded.size();
  }
  EXPECT_LT(static_cast<double>(sizes[1]), 0.9 * static_cast<double>(sizes[0]));
}

// The code models a sign by the signs of the previous symbol and the parent: where signs come
// in runs they cost less than independent ones.
TEST(ModelledSymbols, ModelsSignsByTheirNeighbours) {
  std::mt19937 rng(8);
  std::vector<std::int32_t> runs(12000, 0), independent;
  int sign = 1;
  for (auto& v : runs) {
    if (rng() % 20 == 0) sign = -sign;
    if (rng() % 3 != 0) v = sign * static_cast<std::int32_t>(1 + rng() % 3);
  }
  independent = runs;
  for (auto& v : independent) v = rng() % 2 ? v : -v;
  const SymbolPlan plan = two_level_plan(runs.size());
  const auto size = [&](const std::vector<std::int32_t>& s) {
    return static_cast<double>(encode_modelled(s, plan).size());
  };
  EXPECT_LT(size(runs), 0.9 * size(independent));
  std::vector<std::int32_t> back;
  ASSERT_TRUE(decode_modelled(encode_modelled(runs, plan), plan, back, "test").ok());
  EXPECT_EQ(back, runs);
}

// A magnitude's models follow the scale of its run's recent magnitudes: runs of wide and of
// narrow symbols, whose previous symbols and parents are all "2 or more" alike, code smaller in
// runs than with the same symbols shuffled across them (without the scale, both code to the
// same size). Each run starts its scale afresh.
TEST(ModelledSymbols, LearnsEachRunsScale) {
  std::mt19937 rng(5);
  constexpr std::uint32_t kRun = 16;
  std::vector<std::int32_t> symbols(16000);
  for (std::size_t i = 0; i < symbols.size(); ++i) {
    const bool wide = (i / kRun) % 2 == 1;
    const auto size = static_cast<std::int32_t>(wide ? 256 + rng() % 768 : 2 + rng() % 6);
    symbols[i] = rng() % 2 ? size : -size;
  }
  std::vector<std::int32_t> shuffled = symbols;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  SymbolPlan plan;
  for (std::uint32_t first = 0; first < symbols.size(); first += kRun) {
    SymbolRun run;
    run.first = first;
    run.count = kRun;
    plan.add(run);
  }
  std::size_t sizes[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const std::vector<std::int32_t>& s = i == 0 ? symbols : shuffled;
    const Bytes coded = encode_modelled(s, plan);
    std::vector<std::int32_t> back;
    ASSERT_TRUE(decode_modelled(coded, plan, back, "test").ok());
    EXPECT_EQ(back, s);
    sizes[i] = coded.size();
  }
  EXPECT_LT(static_cast<double>(sizes[0]), 0.95 * static_cast<double>(sizes[1]));
}

// Magnitudes at each edge of the code: widths 1 to 3, the last width with a model of its own
// (14 bits) and the first sharing one, raw bits in one piece and in two (past 16), and int32's
// extremes.
TEST(ModelledSymbols, ExtremeValuesRoundTrip) {
  const std::vector<std::int32_t> symbols = {0,
                                             1,
                                             -1,
                                             2,
                                             3,
                                             -4,
                                             7,
                                             14,
                                             15,
                                             -15,
                                             16,
                                             1000,
                                             16383,
                                             16384,
                                             -16384,
                                             65551,
                                             -65552,
                                             (1 << 18) - 1,
                                             1 << 18,
                                             -(1 << 19),
                                             std::numeric_limits<std::int32_t>::max(),
                                             std::numeric_limits<std::int32_t>::min(),
                                             std::numeric_limits<std::int32_t>::min() + 1,
                                             0};
  const SymbolPlan plan = two_level_plan(symbols.size());
  std::vector<std::int32_t> back;
  ASSERT_TRUE(decode_modelled(encode_modelled(symbols, plan), plan, back, "test").ok());
  EXPECT_EQ(back, symbols);
}

TEST(ModelledSymbols, HostileBytesGiveSymbolsOrANamedError) {
  const SymbolPlan plan = two_level_plan(300);
  std::mt19937 rng(4);
  int errors = 0;
  for (int round = 0; round < 600; ++round) {
    Bytes data(rng() % 64);
    for (auto& b : data) b = static_cast<std::uint8_t>(round % 4 < 2 ? 0xFF : rng());
    std::vector<std::int32_t> out;
    const Status st = decode_modelled(data, plan, out, "block 7 residuals");
    if (!st) {
      ++errors;
      EXPECT_EQ(st.error().code, ErrorCode::kCorrupt);
      EXPECT_NE(st.error().message.find("block 7 residuals"), std::string::npos);
    } else {
      EXPECT_EQ(out.size(), plan.size());
    }
  }
  // All-0xFF bytes escape to the largest magnitudes, which do not fit an int32.
  EXPECT_GT(errors, 0);
}

// A plan whose runs name symbols outside the section, or an unknown kind, is refused.
SymbolPlan with_run(SymbolRun run) {
  SymbolPlan plan = two_level_plan(10);
  plan.add(run);
  return plan;
}

TEST(ModelledSymbols, APlanOutsideItsSectionIsCorrupt) {
  std::vector<std::int32_t> out;
  // 0 and 7 lie within the 12 symbols of that plan; 0, 7 and 14 leave its 13.
  SymbolRun past_the_end;
  past_the_end.first = 0;
  past_the_end.stride = 7;
  past_the_end.count = 2;
  ASSERT_TRUE(decode_modelled(Bytes{}, with_run(past_the_end), out, "section").ok());
  past_the_end.count = 3;
  SymbolPlan plan = with_run(past_the_end);
  const Status st = decode_modelled(Bytes{1, 2, 3}, plan, out, "section");
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(st.error().message.find("section"), std::string::npos);

  // Plans of 11 symbols: the ten of two_level_plan(10) and one more run of one.
  const auto fits = [&](const SymbolRun& run) {
    return decode_modelled(Bytes{}, with_run(run), out, "section").ok();
  };
  SymbolRun one;
  one.count = 1;
  SymbolRun parent = one;
  parent.parent_first = 10;  // the last symbol
  parent.parent_count = 1;
  EXPECT_TRUE(fits(parent));
  parent.parent_count = 2;
  EXPECT_FALSE(fits(parent));
  SymbolRun component = one;
  component.component = 10;
  EXPECT_TRUE(fits(component));
  component.component = 11;
  EXPECT_FALSE(fits(component));
  SymbolRun kind = one;
  kind.kind = kSymbolKinds;
  EXPECT_FALSE(fits(kind));
}

// Block sections: the writer keeps the smallest of raw varints, zstd and the
// modelled code, and the reader takes each back.
TEST(SymbolSections, EachModeIsChosenWhereSmallestAndReadsBack) {
  struct Case {
    std::vector<std::int32_t> symbols;
    bool with_plan;
    std::uint64_t mode;
  };
  std::vector<std::int32_t> repeating(4000);
  for (std::size_t i = 0; i < repeating.size(); ++i)
    repeating[i] = static_cast<std::int32_t>(i % 50) * 1000;
  const std::vector<Case> cases = {
      {{3, -2, 0}, true, 0}, {repeating, false, 1}, {detail_like(8000, 2), true, 2}};
  for (const Case& c : cases) {
    const SymbolPlan plan = two_level_plan(c.symbols.size());
    ByteWriter w;
    write_section(c.symbols, 19, c.with_plan ? &plan : nullptr, w);
    ByteReader peek(w.buffer(), "test");
    std::uint64_t head = 0;
    ASSERT_TRUE(peek.varint(head));
    EXPECT_EQ(head & 3, c.mode) << c.symbols.size();
    ByteReader r(w.buffer(), "test");
    std::vector<std::int32_t> back;
    const Status st = read_section(
        r, c.symbols.size(), [&]() -> const SymbolPlan& { return plan; }, back, "test");
    ASSERT_TRUE(st.ok()) << st.error().message;
    EXPECT_EQ(back, c.symbols);
    EXPECT_TRUE(r.at_end());
  }
  // Mode 3 does not exist.
  ByteWriter bad;
  bad.varint((1 << 2) | 3);
  bad.u8(0);
  ByteReader r(bad.buffer(), "test");
  std::vector<std::int32_t> back;
  const SymbolPlan one = two_level_plan(1);
  const Status st = read_section(
      r, 1, [&]() -> const SymbolPlan& { return one; }, back, "block 0 root");
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("unknown section mode 3"), std::string::npos);
}

}  // namespace
}  // namespace mocarc::codec
