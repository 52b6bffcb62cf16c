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

// The context of a symbol from its kind and the classes of its previous symbol and its parent
// (a missing one counts as 0).
int neighbour_context(int kind, std::int32_t previous, std::int32_t parent,
                      int (*classify)(std::int32_t)) {
  return (kind * kClasses + classify(previous)) * kClasses + classify(parent);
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

std::uint64_t magnitude_of(std::int32_t s) {
  return static_cast<std::uint64_t>(std::abs(static_cast<std::int64_t>(s)));
}

// The code, one symbol at a time in its contexts: put codes a symbol; zero() then get() read
// one, get() a nonzero symbol's sign and |s|. Probabilities count first (CountingBitModel), and
// - the zero flag in the neighbour context and the activity of the symbol's component: the
//   share of nonzero symbols among those of the component coded so far (none yet, below 5%,
//   20%, 50%, or more), so a channel that rarely moves keeps its zeros cheap;
// - the sign in the kind and the signs of the previous symbol and the parent;
// - |s| by its width w (bit_width, 1 to 32) in unary, the bit below its top, and w - 2 raw bits:
//   the width's and that bit's models are chosen by the kind and the run's scale, the octave of
//   a running mean of |s| over the run plus the parent's |s|. Fine symbols range over a dozen
//   octaves from one joint axis to the next, which sizes 0, 1 and 2+ cannot tell apart
//   (docs/codec.md, "Entropy coding of the symbols").
class SymbolCoder {
 public:
  explicit SymbolCoder(const SymbolPlan& plan) {
    std::int32_t components = 0;
    for (const SymbolRun& r : plan.runs()) components = std::max(components, r.component + 1);
    activity_.assign(static_cast<std::size_t>(components), Activity{});
  }

  // The symbols of a run share a kind and a component.
  void start_run(const SymbolRun& run) {
    kind_ = run.kind;
    activity_of_run_ = run.component >= 0 ? &activity_[run.component] : &no_component_;
    scale_ = 0;
  }

  void put(RangeEncoder& rc, std::int32_t s, std::int32_t previous, std::int32_t parent) {
    const int neighbours = neighbour_context(kind_, previous, parent, size_class);
    Magnitude& m = magnitude_[magnitude_context(parent)];
    rc.bit(zero_[neighbours * kActivityClasses + activity_of_run_->klass()], s != 0);
    activity_of_run_->count(s);
    const std::uint64_t magnitude = magnitude_of(s);
    follow_scale(magnitude);
    if (s == 0) return;
    rc.bit(sign_[neighbour_context(kind_, previous, parent, sign_class)], s < 0);
    const int width = std::bit_width(magnitude);
    for (int w = 1; w < width; ++w) rc.bit(m.width[width_model(w)], 1);
    if (width < kMaxWidth) rc.bit(m.width[width_model(width)], 0);
    if (width < 2) return;
    rc.bit(m.top[width_model(width)], static_cast<int>((magnitude >> (width - 2)) & 1));
    put_raw(rc, magnitude & ((std::uint64_t{1} << (width - 2)) - 1), width - 2);
  }
  bool zero(RangeDecoder& rc, std::int32_t previous, std::int32_t parent) {
    const int neighbours = neighbour_context(kind_, previous, parent, size_class);
    magnitude_of_symbol_ = &magnitude_[magnitude_context(parent)];
    const bool is_zero =
        rc.bit(zero_[neighbours * kActivityClasses + activity_of_run_->klass()]) == 0;
    activity_of_run_->count(is_zero ? 0 : 1);
    if (is_zero) follow_scale(0);
    return is_zero;
  }
  // |s| of a nonzero symbol, up to 2^32 - 1: the caller checks that it fits the sign's int32.
  std::uint64_t get(RangeDecoder& rc, std::int32_t previous, std::int32_t parent, bool& negative) {
    negative = rc.bit(sign_[neighbour_context(kind_, previous, parent, sign_class)]) != 0;
    Magnitude& m = *magnitude_of_symbol_;
    int width = 1;
    while (width < kMaxWidth && rc.bit(m.width[width_model(width)]) != 0) ++width;
    std::uint64_t magnitude = 1;
    if (width >= 2) {
      magnitude = 2 | static_cast<std::uint64_t>(rc.bit(m.top[width_model(width)]));
      magnitude = (magnitude << (width - 2)) | get_raw(rc, width - 2);
    }
    follow_scale(magnitude);
    return magnitude;
  }

 private:
  // An int32's |s| is at most 2^31: 32 bits wide. Widths from 15 on share their models: so
  // large a detail is rare.
  static constexpr int kMaxWidth = 32;
  static constexpr int kWidthModels = 16;
  static int width_model(int w) { return std::min(w, kWidthModels - 1); }
  // The scale's octave: bit_width of (the run's running mean of |s|) + the parent's |s|, at most
  // kScaleOctaves; a running mean that halves its distance to each new |s|, in quarters.
  static constexpr int kScaleOctaves = 10;
  int magnitude_context(std::int32_t parent) const {
    const std::uint64_t scale = (scale_ >> 2) + magnitude_of(parent);
    return kind_ * (kScaleOctaves + 1) +
           std::min(static_cast<int>(std::bit_width(scale)), kScaleOctaves);
  }
  void follow_scale(std::uint64_t magnitude) { scale_ = (scale_ + (magnitude << 2)) >> 1; }
  static constexpr int kActivityClasses = 5;
  // A component's nonzero symbols among those coded so far.
  struct Activity {
    std::uint32_t nonzero = 0, seen = 0;
    bool counted = true;  // false for the stand-in of symbols without a component
    int klass() const {
      if (seen == 0) return 0;
      if (nonzero * 20 < seen) return 1;
      if (nonzero * 5 < seen) return 2;
      if (nonzero * 2 < seen) return 3;
      return 4;
    }
    void count(std::int32_t s) {
      if (!counted) return;
      nonzero += s != 0;
      ++seen;
    }
  };
  struct Magnitude {
    std::array<CountingBitModel, kWidthModels> width;  // [w]: whether |s| is wider than w bits
    std::array<CountingBitModel, kWidthModels> top;    // [w]: the bit below the top of w bits
  };
  std::array<CountingBitModel, kNeighbourContexts * kActivityClasses> zero_{};
  std::array<CountingBitModel, kNeighbourContexts> sign_{};
  std::array<Magnitude, kSymbolKinds*(kScaleOctaves + 1)> magnitude_{};
  std::vector<Activity> activity_;
  Activity no_component_{0, 0, false};
  Activity* activity_of_run_ = &no_component_;
  int kind_ = 0;
  std::uint64_t scale_ = 0;                   // the run's running mean of |s|, in quarters
  Magnitude* magnitude_of_symbol_ = nullptr;  // between zero() and get()
};

// Every symbol a run names, and its parents, lie in a section of `count` symbols.
bool plan_fits(const SymbolPlan& plan, std::size_t count) {
  const auto last_within = [count](std::int64_t first, std::uint64_t stride, std::uint64_t n) {
    return n == 0 || (first >= 0 && static_cast<std::uint64_t>(first) + (n - 1) * stride <
                                        static_cast<std::uint64_t>(count));
  };
  for (const SymbolRun& r : plan.runs()) {
    if (r.kind >= kSymbolKinds || r.component >= static_cast<std::int64_t>(count)) return false;
    if (!last_within(r.first, r.stride, r.count)) return false;
    if (r.parent_first >= 0 && !last_within(r.parent_first, r.parent_stride, r.parent_count))
      return false;
  }
  return true;
}

// Visits a run's symbols in order: visit(index, parent) with the parent's index, or -1.
template <class Visit>
void for_each_in_run(const SymbolRun& r, Visit&& visit) {
  const bool has_parent = r.parent_first >= 0;
  for (std::uint32_t m = 0; m < r.count; ++m) {
    const std::size_t index = r.first + static_cast<std::size_t>(m) * r.stride;
    const std::int64_t parent =
        has_parent && (m >> 1) < r.parent_count
            ? r.parent_first + static_cast<std::int64_t>(m >> 1) * r.parent_stride
            : -1;
    visit(index, parent);
  }
}

}  // namespace

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan) {
  RangeEncoder rc;
  SymbolCoder code(plan);
  for (const SymbolRun& run : plan.runs()) {
    code.start_run(run);
    std::int32_t previous = 0;
    for_each_in_run(run, [&](std::size_t index, std::int64_t parent) {
      const std::int32_t s = symbols[index];
      code.put(rc, s, previous, parent >= 0 ? symbols[parent] : 0);
      previous = s;
    });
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
  for (const SymbolRun& run : plan.runs()) {
    code.start_run(run);
    std::int32_t previous = 0;
    std::int64_t outside = -1;  // the index of a symbol that does not fit an int32
    for_each_in_run(run, [&](std::size_t index, std::int64_t parent_index) {
      if (outside >= 0) return;
      const std::int32_t parent = parent_index >= 0 ? symbols[parent_index] : 0;
      if (code.zero(rc, previous, parent)) {
        previous = 0;
        return;
      }
      bool negative = false;
      const std::uint64_t magnitude = code.get(rc, previous, parent, negative);
      // |s| must fit an int32 of the sign read.
      const std::uint64_t limit = negative ? std::uint64_t{1} << 31 : (std::uint64_t{1} << 31) - 1;
      if (magnitude > limit) {
        outside = static_cast<std::int64_t>(index);
        return;
      }
      const auto size = static_cast<std::int64_t>(magnitude);
      previous = static_cast<std::int32_t>(negative ? -size : size);
      symbols[index] = previous;
    });
    if (outside >= 0) {
      return make_error(ErrorCode::kCorrupt, std::string(what) + ": symbol " +
                                                 std::to_string(outside) + " is outside 32 bits");
    }
  }
  return Status::success();
}

}  // namespace mocarc::codec
