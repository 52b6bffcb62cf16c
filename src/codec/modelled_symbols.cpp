#include "codec/modelled_symbols.h"

#include <array>
#include <bit>
#include <cstdlib>
#include <string>

#include "codec/range_coder.h"

namespace mocarc::codec {

namespace {

// Magnitudes up to kUnary code as unary bits, each in a context of its own; larger ones escape
// to an Exp-Golomb code of raw bits.
constexpr std::uint32_t kUnary = 14;
constexpr int kClasses = 3;  // |s| = 0, 1, 2 or more

template <class Model>
struct SymbolModels {
  Model zero, sign;
  std::array<Model, kUnary> magnitude;
};

int size_class(std::int32_t s) { return s == 0 ? 0 : (s == 1 || s == -1) ? 1 : 2; }

template <class Model>
class Contexts {
 public:
  Contexts() : models_(kSymbolKinds * kClasses * kClasses) {}
  SymbolModels<Model>& of(const SymbolContext& c, std::span<const std::int32_t> symbols) {
    const int previous = c.previous >= 0 ? size_class(symbols[c.previous]) : 0;
    const int parent = c.parent >= 0 ? size_class(symbols[c.parent]) : 0;
    return models_[(c.kind * kClasses + previous) * kClasses + parent];
  }

 private:
  std::vector<SymbolModels<Model>> models_;
};

bool plan_fits(const SymbolPlan& plan, std::size_t count) {
  for (const SymbolContext& c : plan) {
    if (c.index >= count || c.kind >= kSymbolKinds) return false;
    if (c.previous >= static_cast<std::int64_t>(count) ||
        c.parent >= static_cast<std::int64_t>(count))
      return false;
  }
  return true;
}

template <class Model>
Bytes encode_with(std::span<const std::int32_t> symbols, const SymbolPlan& plan) {
  RangeEncoder rc;
  Contexts<Model> contexts;
  for (const SymbolContext& c : plan) {
    SymbolModels<Model>& m = contexts.of(c, symbols);
    const std::int32_t s = symbols[c.index];
    rc.bit(m.zero, s != 0);
    if (s == 0) continue;
    rc.bit(m.sign, s < 0);
    const std::uint32_t magnitude =
        static_cast<std::uint32_t>(std::abs(static_cast<std::int64_t>(s)) - 1);
    std::uint32_t i = 0;
    for (; i < kUnary; ++i) {
      const int more = magnitude > i;
      rc.bit(m.magnitude[i], more);
      if (!more) break;
    }
    if (i < kUnary) continue;
    // Exp-Golomb of the excess: its bit width less one in 5 bits, then the bits below the top.
    const std::uint64_t excess = static_cast<std::uint64_t>(magnitude - kUnary) + 1;
    const int width = std::bit_width(excess);
    rc.direct_bits(static_cast<std::uint32_t>(width - 1), 5);
    const std::uint64_t low = excess & ((std::uint64_t{1} << (width - 1)) - 1);
    if (width - 1 > 16) {
      rc.direct_bits(static_cast<std::uint32_t>(low >> 16), width - 1 - 16);
      rc.direct_bits(static_cast<std::uint32_t>(low & 0xFFFFu), 16);
    } else {
      rc.direct_bits(static_cast<std::uint32_t>(low), width - 1);
    }
  }
  return rc.finish();
}

template <class Model>
Status decode_with(ByteView data, const SymbolPlan& plan, std::vector<std::int32_t>& symbols,
                   std::string_view what) {
  const auto corrupt = [&](const std::string& why) {
    return make_error(ErrorCode::kCorrupt, std::string(what) + ": " + why);
  };
  symbols.assign(plan.size(), 0);
  if (!plan_fits(plan, plan.size())) return corrupt("symbol plan does not fit its section");
  RangeDecoder rc(data);
  Contexts<Model> contexts;
  for (const SymbolContext& c : plan) {
    SymbolModels<Model>& m = contexts.of(c, symbols);
    if (rc.bit(m.zero) == 0) continue;
    const bool negative = rc.bit(m.sign) != 0;
    std::uint64_t magnitude = 0;
    while (magnitude < kUnary && rc.bit(m.magnitude[magnitude]) != 0) ++magnitude;
    if (magnitude == kUnary) {
      const int width = static_cast<int>(rc.direct_bits(5)) + 1;
      std::uint64_t low = 0;
      if (width - 1 > 16) {
        low = static_cast<std::uint64_t>(rc.direct_bits(width - 1 - 16)) << 16;
        low |= rc.direct_bits(16);
      } else {
        low = rc.direct_bits(width - 1);
      }
      magnitude += ((std::uint64_t{1} << (width - 1)) | low) - 1;
    }
    // |s| = magnitude + 1 must fit an int32 of the sign read.
    const std::uint64_t limit = negative ? std::uint64_t{1} << 31 : (std::uint64_t{1} << 31) - 1;
    if (magnitude + 1 > limit)
      return corrupt("symbol " + std::to_string(c.index) + " is outside 32 bits");
    const auto size = static_cast<std::int64_t>(magnitude + 1);
    symbols[c.index] = static_cast<std::int32_t>(negative ? -size : size);
  }
  return Status::success();
}

}  // namespace

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan,
                      Adaptation adaptation) {
  return adaptation == Adaptation::kCounting ? encode_with<CountingBitModel>(symbols, plan)
                                             : encode_with<BitModel>(symbols, plan);
}

Status decode_modelled(ByteView data, const SymbolPlan& plan, Adaptation adaptation,
                       std::vector<std::int32_t>& symbols, std::string_view what) {
  return adaptation == Adaptation::kCounting
             ? decode_with<CountingBitModel>(data, plan, symbols, what)
             : decode_with<BitModel>(data, plan, symbols, what);
}

}  // namespace mocarc::codec
