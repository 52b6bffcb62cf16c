// Context-modelled coding of pyramid symbols (the modelled sections of PGA blocks). Each symbol's
// zero flag, sign and magnitude go through the range coder (codec/range_coder.h), with
// probabilities that count first (CountingBitModel), in a context the decoder can rebuild: the
// symbol's kind (its pyramid level) and two symbols it already has, the previous symbol of its
// component on that level and its parent (the same component's nearest symbol one level
// coarser): their sizes for the zero flag, their signs for the sign. The zero flag also sees its
// component's activity so far. A magnitude is its width in unary and the bit below its top, both
// modelled by the octave of the run's recent magnitudes and the parent's, then raw bits. Pyramid
// details shrink level by level and cluster in time, so these contexts tell a likely zero from a
// likely large value; zstd sees only bytes (docs/codec.md).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec {

inline constexpr int kSymbolKinds = 16;

// A run of a section's symbols, in coding order: `count` symbols at first, first + stride, ...
// Each one's previous symbol is the one before it in the run, and the m-th one's parent is the
// (m / 2)-th symbol of the parent run (one pyramid level coarser) while that run has one. Every
// context symbol is coded before the symbol it is a context of.
struct SymbolRun {
  std::uint32_t first = 0;
  std::uint32_t stride = 1;
  std::uint32_t count = 0;
  std::int64_t parent_first = -1;  // -1: no parent
  std::uint32_t parent_stride = 1;
  std::uint32_t parent_count = 0;
  std::uint8_t kind = 0;  // < kSymbolKinds
  // The run's component in its section, whose share of nonzero symbols so far is a context;
  // -1 for none.
  std::int32_t component = -1;
};

// A section's symbols as runs: a few per pyramid level and component, however long the section.
class SymbolPlan {
 public:
  void add(const SymbolRun& run) {
    runs_.push_back(run);
    size_ += run.count;
  }
  void clear() {
    runs_.clear();
    size_ = 0;
  }
  std::span<const SymbolRun> runs() const { return runs_; }
  std::size_t size() const { return size_; }  // symbols in all runs

 private:
  std::vector<SymbolRun> runs_;
  std::size_t size_ = 0;
};

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan);
// Resizes `symbols` to the plan's size. Fails (kCorrupt, naming `what`) on a plan that does not
// fit, or a coded magnitude outside int32.
Status decode_modelled(ByteView data, const SymbolPlan& plan, std::vector<std::int32_t>& symbols,
                       std::string_view what);

}  // namespace mocarc::codec
