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
  // Symbol m of component c on level l is at first(l, c) + m * stride.
  const std::size_t stride = component_major ? 1 : d;
  auto first = [&](int l, std::size_t c) {
    return component_major ? start[l] + c * count[l] : start[l] + c;
  };
  auto add_level = [&](int l, int parent_level, std::uint8_t kind) {
    for (std::size_t c = 0; c < d; ++c) {
      SymbolRun run;
      run.first = static_cast<std::uint32_t>(first(l, c));
      run.stride = static_cast<std::uint32_t>(stride);
      run.count = static_cast<std::uint32_t>(count[l]);
      if (parent_level > 0) {
        run.parent_first = static_cast<std::int64_t>(first(parent_level, c));
        run.parent_stride = run.stride;
        run.parent_count = static_cast<std::uint32_t>(count[parent_level]);
      }
      run.kind = kind;
      // The residuals' components (joint axes) differ most in how often they move, so their
      // activity is a context.
      if (component_major) run.component = static_cast<std::int32_t>(c);
      plan.add(run);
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
    append_plan(0, n, s.dimension, dropped, s.id == kResiduals, 0, c.plan);
    if (s.id == kRoot) append_plan(c.plan.size(), n, 3, dropped, false, 5, c.plan);
    c.dimension = s.dimension;
    c.samples = n;
    c.dropped = dropped;
  }
  return c.plan;
}

}  // namespace mocarc::codec::pga
