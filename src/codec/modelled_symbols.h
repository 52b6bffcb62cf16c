// Context-modelled coding of pyramid symbols (PGA block formats 5 and 6). Each symbol's zero flag,
// sign and magnitude go through the range coder (codec/range_coder.h) in a context the decoder can
// rebuild: the symbol's kind (its pyramid level), and the sizes of the previous symbol of its
// component on that level and of its parent, the same component's nearest symbol one level
// coarser. Pyramid details shrink level by level and cluster in time, so these contexts tell a
// likely zero from a likely large value; zstd sees only bytes (docs/codec.md).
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
};
using SymbolPlan = std::vector<SymbolContext>;

// How the contexts' probabilities adapt (codec/range_coder.h): kFixedRate in block format 5,
// kCounting from format 6.
enum class Adaptation { kFixedRate, kCounting };

Bytes encode_modelled(std::span<const std::int32_t> symbols, const SymbolPlan& plan,
                      Adaptation adaptation);
// Resizes `symbols` to the plan's size. Fails (kCorrupt, naming `what`) on a plan that does not
// fit, or a coded magnitude outside int32.
Status decode_modelled(ByteView data, const SymbolPlan& plan, Adaptation adaptation,
                       std::vector<std::int32_t>& symbols, std::string_view what);

}  // namespace mocarc::codec
