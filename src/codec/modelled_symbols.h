// Context-modelled coding of pyramid symbols (the modelled sections of PGA blocks). Each symbol's
// zero flag, sign and magnitude go through the range coder (codec/range_coder.h), with
// probabilities that count first (CountingBitModel), in a context the decoder can rebuild: the
// symbol's kind (its pyramid level) and two symbols it already has, the previous symbol of its
// component on that level and its parent (the same component's nearest symbol one level
// coarser): their sizes for the zero flag and the magnitude, their signs for the sign. The zero
// flag also sees its component's activity so far. Past a flag for |s| > 1, a magnitude takes an
// Exp-Golomb code whose prefix is modelled. Pyramid details shrink level by level and cluster in
// time, so these contexts tell a likely zero from a likely large value; zstd sees only bytes
// (docs/codec.md).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec {

inline constexpr int kSymbolKinds = 16;

// One symbol of a section, in coding order: every context symbol is coded before it.
struct SymbolContext {
  std::uint32_t index = 0;  // into the section's symbol array
  std::int32_t previous = -1;
  std::int32_t parent = -1;
  std::uint8_t kind = 0;  // < kSymbolKinds
  // The symbol's component in its section, whose share of nonzero symbols so far is a context;
  // -1 for none.
  std::int32_t component = -1;
};
using SymbolPlan = std::vector<SymbolContext>;

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan);
// Resizes `symbols` to the plan's size. Fails (kCorrupt, naming `what`) on a plan that does not
// fit, or a coded magnitude outside int32.
Status decode_modelled(ByteView data, const SymbolPlan& plan, std::vector<std::int32_t>& symbols,
                       std::string_view what);

}  // namespace mocarc::codec
