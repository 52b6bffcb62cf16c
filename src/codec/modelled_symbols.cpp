#include "codec/modelled_symbols.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <string>

#include "codec/range_coder.h"

namespace mocarc::codec {

namespace {

constexpr int kClasses = 3;  // |s| = 0, 1, 2 or more; or a sign: none, +, -

int size_class(std::int32_t s) { return s == 0 ? 0 : (s == 1 || s == -1) ? 1 : 2; }
int sign_class(std::int32_t s) { return s == 0 ? 0 : s > 0 ? 1 : 2; }

// The context of a symbol from its kind and the sizes of its previous symbol and its parent.
int neighbour_context(const SymbolContext& c, std::span<const std::int32_t> symbols,
                      int (*classify)(std::int32_t)) {
  const int previous = c.previous >= 0 ? classify(symbols[c.previous]) : 0;
  const int parent = c.parent >= 0 ? classify(symbols[c.parent]) : 0;
  return (c.kind * kClasses + previous) * kClasses + parent;
}
constexpr int kNeighbourContexts = kSymbolKinds * kClasses * kClasses;

// `count` (at most 32) raw bits of `value`, in pieces the range coder takes.
void put_raw(RangeEncoder& rc, std::uint64_t value, int count) {
  if (count > 16) {
    rc.direct_bits(static_cast<std::uint32_t>(value >> 16), count - 16);
    rc.direct_bits(static_cast<std::uint32_t>(value & 0xFFFFu), 16);
  } else {
    rc.direct_bits(static_cast<std::uint32_t>(value), count);
  }
}

std::uint64_t get_raw(RangeDecoder& rc, int count) {
  if (count > 16) {
    const std::uint64_t high = rc.direct_bits(count - 16);
    return (high << 16) | rc.direct_bits(16);
  }
  return rc.direct_bits(count);
}

// |s| - 1 of a nonzero symbol.
std::uint32_t magnitude_of(std::int32_t s) {
  return static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(s)) - 1);
}

// Codes min(magnitude, N) in unary, bit i in models[i]; true when that ends the magnitude's code
// (magnitude < N).
template <class Model, std::size_t N>
bool put_unary(RangeEncoder& rc, std::array<Model, N>& models, std::uint32_t magnitude) {
  for (std::uint32_t i = 0; i < N; ++i) {
    const int more = magnitude > i;
    rc.bit(models[i], more);
    if (!more) return true;
  }
  return false;
}

// The code, one symbol at a time in its contexts: put(rc, c, symbols) codes symbols[c.index];
// get(rc, c, symbols, magnitude, negative) reads a nonzero symbol's sign and |s| - 1 after zero()
// said it is not 0, and returns false when the magnitude leaves 32 bits. Probabilities count
// first (CountingBitModel), and
// - the zero flag in the neighbour context and the activity of the symbol's component: the
//   share of nonzero symbols among those of the component coded so far (none yet, below 5%,
//   20%, 50%, or more), so a channel that rarely moves keeps its zeros cheap;
// - the sign in the kind and the signs of the previous symbol and the parent;
// - |s| - 1 in unary up to kUnary, then the rest in an Exp-Golomb code whose prefix (its width
//   less one, in unary) is modelled bit by bit and whose suffix bits are raw, in the models of
//   the neighbour context.
class SymbolCoder {
 public:
  explicit SymbolCoder(const SymbolPlan& plan)
      : zero_(kNeighbourContexts * kActivityClasses),
        sign_(kNeighbourContexts),
        magnitude_(kNeighbourContexts) {
    std::int32_t components = 0;
    for (const SymbolContext& c : plan) components = std::max(components, c.component + 1);
    nonzero_.assign(static_cast<std::size_t>(components), 0);
    seen_.assign(static_cast<std::size_t>(components), 0);
  }

  void put(RangeEncoder& rc, const SymbolContext& c, std::span<const std::int32_t> symbols) {
    const std::int32_t s = symbols[c.index];
    const int neighbours = neighbour_context(c, symbols, size_class);
    rc.bit(zero_[neighbours * kActivityClasses + activity(c)], s != 0);
    if (s == 0) return;
    rc.bit(sign_[neighbour_context(c, symbols, sign_class)], s < 0);
    Magnitude& m = magnitude_[neighbours];
    const std::uint32_t magnitude = magnitude_of(s);
    if (put_unary(rc, m.unary, magnitude)) return;
    const std::uint64_t excess = static_cast<std::uint64_t>(magnitude - kUnary) + 1;
    const int width = std::bit_width(excess) - 1;
    for (int i = 0; i < width; ++i) rc.bit(m.prefix[prefix_model(i)], 1);
    rc.bit(m.prefix[prefix_model(width)], 0);
    put_raw(rc, excess & ((std::uint64_t{1} << width) - 1), width);
  }
  bool zero(RangeDecoder& rc, const SymbolContext& c, std::span<const std::int32_t> symbols) {
    neighbours_ = neighbour_context(c, symbols, size_class);
    return rc.bit(zero_[neighbours_ * kActivityClasses + activity(c)]) == 0;
  }
  bool get(RangeDecoder& rc, const SymbolContext& c, std::span<const std::int32_t> symbols,
           std::uint64_t& magnitude, bool& negative) {
    negative = rc.bit(sign_[neighbour_context(c, symbols, sign_class)]) != 0;
    Magnitude& m = magnitude_[neighbours_];
    magnitude = 0;
    while (magnitude < kUnary && rc.bit(m.unary[magnitude]) != 0) ++magnitude;
    if (magnitude < kUnary) return true;
    int width = 0;
    while (rc.bit(m.prefix[prefix_model(width)]) != 0) {
      if (++width > kMaxWidth) return false;
    }
    magnitude += ((std::uint64_t{1} << width) | get_raw(rc, width)) - 1;
    return true;
  }
  // Counts symbol s, just coded, in its component's activity.
  void count(const SymbolContext& c, std::int32_t s) {
    if (c.component < 0) return;
    nonzero_[c.component] += s != 0;
    ++seen_[c.component];
  }

 private:
  static constexpr std::uint32_t kUnary = 1;
  // |s| - 1 - kUnary + 1 < 2^31: a width (less one) of at most 30. Widths from 15 on share a
  // model: so large a detail is rare.
  static constexpr int kMaxWidth = 30;
  static constexpr int kPrefixModels = 16;
  static int prefix_model(int i) { return std::min(i, kPrefixModels - 1); }
  static constexpr int kActivityClasses = 5;
  int activity(const SymbolContext& c) const {
    if (c.component < 0) return 0;
    const std::uint32_t nonzero = nonzero_[c.component], seen = seen_[c.component];
    if (seen == 0) return 0;
    if (nonzero * 20 < seen) return 1;
    if (nonzero * 5 < seen) return 2;
    if (nonzero * 2 < seen) return 3;
    return 4;
  }
  struct Magnitude {
    std::array<CountingBitModel, kUnary> unary;
    std::array<CountingBitModel, kPrefixModels> prefix;
  };
  std::vector<CountingBitModel> zero_, sign_;
  std::vector<Magnitude> magnitude_;
  std::vector<std::uint32_t> nonzero_, seen_;
  int neighbours_ = 0;
};

bool plan_fits(const SymbolPlan& plan, std::size_t count) {
  for (const SymbolContext& c : plan) {
    if (c.index >= count || c.kind >= kSymbolKinds) return false;
    if (c.previous >= static_cast<std::int64_t>(count) ||
        c.parent >= static_cast<std::int64_t>(count) ||
        c.component >= static_cast<std::int64_t>(count))
      return false;
  }
  return true;
}

}  // namespace

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan) {
  RangeEncoder rc;
  SymbolCoder code(plan);
  for (const SymbolContext& c : plan) {
    code.put(rc, c, symbols);
    code.count(c, symbols[c.index]);
  }
  return rc.finish();
}

Status decode_modelled(ByteView data, const SymbolPlan& plan, std::vector<std::int32_t>& symbols,
                       std::string_view what) {
  symbols.assign(plan.size(), 0);
  if (!plan_fits(plan, plan.size())) {
    return make_error(ErrorCode::kCorrupt,
                      std::string(what) + ": symbol plan does not fit its section");
  }
  RangeDecoder rc(data);
  SymbolCoder code(plan);
  for (const SymbolContext& c : plan) {
    if (code.zero(rc, c, symbols)) {
      code.count(c, 0);
      continue;
    }
    std::uint64_t magnitude = 0;
    bool negative = false;
    const bool fits = code.get(rc, c, symbols, magnitude, negative);
    // |s| = magnitude + 1 must fit an int32 of the sign read.
    const std::uint64_t limit = negative ? std::uint64_t{1} << 31 : (std::uint64_t{1} << 31) - 1;
    if (!fits || magnitude + 1 > limit) {
      return make_error(ErrorCode::kCorrupt, std::string(what) + ": symbol " +
                                                 std::to_string(c.index) + " is outside 32 bits");
    }
    const auto size = static_cast<std::int64_t>(magnitude + 1);
    symbols[c.index] = static_cast<std::int32_t>(negative ? -size : size);
    code.count(c, symbols[c.index]);
  }
  return Status::success();
}

}  // namespace mocarc::codec
