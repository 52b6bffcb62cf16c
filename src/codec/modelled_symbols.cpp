#include "codec/modelled_symbols.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <string>
#include <type_traits>

#include "codec/range_coder.h"

namespace mocarc::codec {

namespace {

constexpr int kClasses = 3;  // |s| = 0, 1, 2 or more

int size_class(std::int32_t s) { return s == 0 ? 0 : (s == 1 || s == -1) ? 1 : 2; }
int sign_class(std::int32_t s) { return s == 0 ? 0 : s > 0 ? 1 : 2; }

// Block format 5: |s| - 1 in unary up to 14, each bit in a model of its own; larger magnitudes
// escape to an Exp-Golomb code of raw bits (its width in 5 bits, then the bits below the top).
struct Format5 {
  using Model = BitModel;
  static constexpr int kActivityClasses = 1;
  static constexpr std::uint32_t kUnary = 14;
  static constexpr std::size_t kMagnitudeModels = kUnary;
  static constexpr bool kSignContexts = false;
};

// Block format 6: one model for |s| > 1, then |s| - 2 in an Exp-Golomb code whose prefix (the
// width of |s| - 1, in unary) is modelled bit by bit and whose suffix bits are raw. The models
// also see the activity of the symbol's component, and signs have contexts of their own.
struct Format6 {
  using Model = CountingBitModel;
  static constexpr int kActivityClasses = 5;
  // |s| - 1 < 2^31, so its width less one is at most 30: 31 prefix models, and a 31st 1 is
  // corrupt.
  static constexpr int kWidths = 31;
  static constexpr std::size_t kMagnitudeModels = 1 + kWidths;
  // The sign is modelled by the kind and the signs of the previous symbol and the parent.
  static constexpr bool kSignContexts = true;
};

template <class Code>
struct SymbolModels {
  typename Code::Model zero, sign;
  std::array<typename Code::Model, Code::kMagnitudeModels> magnitude;
};

// The share of nonzero symbols among those of the component coded so far: none yet, below 5%,
// 20%, 50%, or more. A channel that rarely moves keeps its zeros cheap without slowing the
// models of those that often do.
int activity_class(std::uint32_t nonzero, std::uint32_t seen) {
  if (seen == 0) return 0;
  if (nonzero * 20 < seen) return 1;
  if (nonzero * 5 < seen) return 2;
  if (nonzero * 2 < seen) return 3;
  return 4;
}

template <class Code>
class Contexts {
 public:
  explicit Contexts(const SymbolPlan& plan)
      : models_(kSymbolKinds * kClasses * kClasses * Code::kActivityClasses),
        signs_(Code::kSignContexts ? kSymbolKinds * kClasses * kClasses : 0) {
    if constexpr (Code::kActivityClasses > 1) {
      std::int32_t components = 0;
      for (const SymbolContext& c : plan) components = std::max(components, c.component + 1);
      nonzero_.assign(static_cast<std::size_t>(components), 0);
      seen_.assign(static_cast<std::size_t>(components), 0);
    }
  }
  SymbolModels<Code>& of(const SymbolContext& c, std::span<const std::int32_t> symbols) {
    const int previous = c.previous >= 0 ? size_class(symbols[c.previous]) : 0;
    const int parent = c.parent >= 0 ? size_class(symbols[c.parent]) : 0;
    int activity = 0;
    if constexpr (Code::kActivityClasses > 1) {
      if (c.component >= 0) activity = activity_class(nonzero_[c.component], seen_[c.component]);
    }
    return models_[((c.kind * kClasses + previous) * kClasses + parent) * Code::kActivityClasses +
                   activity];
  }
  typename Code::Model& sign(const SymbolContext& c, std::span<const std::int32_t> symbols,
                             SymbolModels<Code>& m) {
    if constexpr (!Code::kSignContexts) {
      return m.sign;
    } else {
      const int previous = c.previous >= 0 ? sign_class(symbols[c.previous]) : 0;
      const int parent = c.parent >= 0 ? sign_class(symbols[c.parent]) : 0;
      return signs_[(c.kind * kClasses + previous) * kClasses + parent];
    }
  }
  // Counts symbol s (just coded) in its component's activity.
  void count(const SymbolContext& c, std::int32_t s) {
    if constexpr (Code::kActivityClasses > 1) {
      if (c.component < 0) return;
      nonzero_[c.component] += s != 0;
      ++seen_[c.component];
    }
  }

 private:
  std::vector<SymbolModels<Code>> models_;
  std::vector<typename Code::Model> signs_;
  std::vector<std::uint32_t> nonzero_, seen_;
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

// Codes `magnitude` = |s| - 1.
template <class Code>
void put_magnitude(RangeEncoder& rc, SymbolModels<Code>& m, std::uint32_t magnitude) {
  if constexpr (std::is_same_v<Code, Format5>) {
    std::uint32_t i = 0;
    for (; i < Code::kUnary; ++i) {
      const int more = magnitude > i;
      rc.bit(m.magnitude[i], more);
      if (!more) return;
    }
    // Exp-Golomb of the excess: its bit width less one in 5 bits, then the bits below the top.
    const std::uint64_t excess = static_cast<std::uint64_t>(magnitude - Code::kUnary) + 1;
    const int width = std::bit_width(excess);
    rc.direct_bits(static_cast<std::uint32_t>(width - 1), 5);
    put_raw(rc, excess & ((std::uint64_t{1} << (width - 1)) - 1), width - 1);
  } else {
    rc.bit(m.magnitude[0], magnitude > 0);
    if (magnitude == 0) return;
    const std::uint64_t excess = magnitude;  // (|s| - 2) + 1
    const int width = std::bit_width(excess) - 1;
    for (int i = 0; i < width; ++i) rc.bit(m.magnitude[1 + i], 1);
    rc.bit(m.magnitude[1 + width], 0);
    put_raw(rc, excess & ((std::uint64_t{1} << width) - 1), width);
  }
}

// Reads |s| - 1; false when it leaves the code's range.
template <class Code>
bool get_magnitude(RangeDecoder& rc, SymbolModels<Code>& m, std::uint64_t& magnitude) {
  if constexpr (std::is_same_v<Code, Format5>) {
    magnitude = 0;
    while (magnitude < Code::kUnary && rc.bit(m.magnitude[magnitude]) != 0) ++magnitude;
    if (magnitude < Code::kUnary) return true;
    const int width = static_cast<int>(rc.direct_bits(5)) + 1;
    const std::uint64_t low = get_raw(rc, width - 1);
    magnitude += ((std::uint64_t{1} << (width - 1)) | low) - 1;
    return true;
  } else {
    magnitude = 0;
    if (rc.bit(m.magnitude[0]) == 0) return true;
    int width = 0;
    while (rc.bit(m.magnitude[1 + width]) != 0) {
      if (++width == Code::kWidths) return false;
    }
    magnitude = (std::uint64_t{1} << width) | get_raw(rc, width);
    return true;
  }
}

template <class Code>
Bytes encode_with(std::span<const std::int32_t> symbols, const SymbolPlan& plan) {
  RangeEncoder rc;
  Contexts<Code> contexts(plan);
  for (const SymbolContext& c : plan) {
    SymbolModels<Code>& m = contexts.of(c, symbols);
    const std::int32_t s = symbols[c.index];
    rc.bit(m.zero, s != 0);
    if (s != 0) {
      rc.bit(contexts.sign(c, symbols, m), s < 0);
      put_magnitude(rc, m, static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(s)) - 1));
    }
    contexts.count(c, s);
  }
  return rc.finish();
}

template <class Code>
Status decode_with(ByteView data, const SymbolPlan& plan, std::vector<std::int32_t>& symbols,
                   std::string_view what) {
  const auto corrupt = [&](const std::string& why) {
    return make_error(ErrorCode::kCorrupt, std::string(what) + ": " + why);
  };
  symbols.assign(plan.size(), 0);
  if (!plan_fits(plan, plan.size())) return corrupt("symbol plan does not fit its section");
  RangeDecoder rc(data);
  Contexts<Code> contexts(plan);
  for (const SymbolContext& c : plan) {
    SymbolModels<Code>& m = contexts.of(c, symbols);
    if (rc.bit(m.zero) == 0) {
      contexts.count(c, 0);
      continue;
    }
    const bool negative = rc.bit(contexts.sign(c, symbols, m)) != 0;
    std::uint64_t magnitude = 0;
    // |s| = magnitude + 1 must fit an int32 of the sign read.
    const std::uint64_t limit = negative ? std::uint64_t{1} << 31 : (std::uint64_t{1} << 31) - 1;
    if (!get_magnitude(rc, m, magnitude) || magnitude + 1 > limit)
      return corrupt("symbol " + std::to_string(c.index) + " is outside 32 bits");
    const auto size = static_cast<std::int64_t>(magnitude + 1);
    symbols[c.index] = static_cast<std::int32_t>(negative ? -size : size);
    contexts.count(c, symbols[c.index]);
  }
  return Status::success();
}

}  // namespace

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan,
                      ModelledCode code) {
  return code == ModelledCode::kFormat6 ? encode_with<Format6>(symbols, plan)
                                        : encode_with<Format5>(symbols, plan);
}

Status decode_modelled(ByteView data, const SymbolPlan& plan, ModelledCode code,
                       std::vector<std::int32_t>& symbols, std::string_view what) {
  return code == ModelledCode::kFormat6 ? decode_with<Format6>(data, plan, symbols, what)
                                        : decode_with<Format5>(data, plan, symbols, what);
}

}  // namespace mocarc::codec
