#include "codec/pga/streams.h"

#include "codec/pga/pyramid_symbols.h"

namespace mocarc::codec::pga {

std::vector<StreamLayout> streams_of(const Params& p, const SkeletonLayout& l) {
  std::vector<StreamLayout> s = {{kRoot, 3}};
  if (p.k() > 0) {
    if (p.variant == PgaVariant::kCoefficients) {
      s.push_back({kCoefficients, p.k()});
    } else {
      s.push_back({kEndJoints, 3 * static_cast<int>(l.targets.size())});
    }
  }
  const std::size_t moving = moving_count(p);
  if (moving > 0) s.push_back({kTranslations, 3 * static_cast<int>(moving)});
  if (p.residuals && !l.governed.empty())
    s.push_back({kResiduals, 3 * static_cast<int>(l.governed.size())});
  return s;
}

std::uint8_t stream_mask(const std::vector<StreamLayout>& streams) {
  std::uint8_t mask = 0;
  for (const StreamLayout& s : streams) mask |= static_cast<std::uint8_t>(1u << s.id);
  return mask;
}

std::size_t stream_symbol_count(const StreamLayout& s, std::size_t n, int dropped) {
  return symbol_count(n, s.dimension, dropped) + (s.id == kRoot ? symbol_count(n, 3, dropped) : 0);
}

}  // namespace mocarc::codec::pga
