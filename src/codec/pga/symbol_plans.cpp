#include "codec/pga/symbol_plans.h"

#include <algorithm>
#include <vector>

#include "codec/pga/pyramid_symbols.h"
#include "math/pyramid.h"

namespace mocarc::codec::pga {

namespace {

// The coding order and contexts of one pyramid's symbols, stored from `offset` as
// append_symbols lays them out: coarse samples first, then every level, coarser levels before
// finer ones (so that a parent is known before its children), each component's samples in time
// order. Kinds: kind_base for coarse samples, kind_base + min(level, 4) for details.
void append_plan(std::size_t offset, std::size_t n, int dimension, int dropped,
                 bool component_major, int kind_base, SymbolPlan& plan) {
  const int levels = pyramid_levels(n);
  const auto d = static_cast<std::size_t>(dimension);
  // Where each level's symbols start (0: coarse) and how many samples it has.
  std::vector<std::size_t> start(levels + 1, 0), count(levels + 1, 0);
  count[0] = math::pyramid_coarse_count(n, levels);
  start[0] = offset;
  std::size_t next = offset + count[0] * d;
  for (int l = 1; l <= levels; ++l) {
    if (l <= dropped) continue;
    count[l] = math::pyramid_detail_count(n, l);
    start[l] = next;
    next += count[l] * d;
  }
  auto at = [&](int l, std::size_t c, std::size_t m) {
    return static_cast<std::int32_t>(component_major ? start[l] + c * count[l] + m
                                                     : start[l] + m * d + c);
  };
  auto add_level = [&](int l, int parent_level, std::uint8_t kind) {
    for (std::size_t c = 0; c < d; ++c) {
      for (std::size_t m = 0; m < count[l]; ++m) {
        SymbolContext sc;
        sc.index = static_cast<std::uint32_t>(at(l, c, m));
        sc.previous = m > 0 ? at(l, c, m - 1) : -1;
        sc.parent =
            parent_level > 0 && m / 2 < count[parent_level] ? at(parent_level, c, m / 2) : -1;
        sc.kind = kind;
        // The residuals' components (joint axes) differ most in how often they move, so their
        // activity is a context.
        if (component_major) sc.component = static_cast<std::int32_t>(c);
        plan.push_back(sc);
      }
    }
  };
  add_level(0, 0, static_cast<std::uint8_t>(kind_base));
  for (int l = levels; l > dropped; --l) {
    add_level(l, l < levels ? l + 1 : 0, static_cast<std::uint8_t>(kind_base + std::min(l, 4)));
  }
}

}  // namespace

const SymbolPlan& SymbolPlans::of(const StreamLayout& s, std::size_t n, int dropped) {
  Cached& c = cache_[s.id];
  if (c.dimension != s.dimension || c.samples != n || c.dropped != dropped) {
    c.plan.clear();
    c.plan.reserve(stream_symbol_count(s, n, dropped));
    append_plan(0, n, s.dimension, dropped, s.id == kResiduals, 0, c.plan);
    if (s.id == kRoot) append_plan(c.plan.size(), n, 3, dropped, false, 5, c.plan);
    c.dimension = s.dimension;
    c.samples = n;
    c.dropped = dropped;
  }
  return c.plan;
}

}  // namespace mocarc::codec::pga
