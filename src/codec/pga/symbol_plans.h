// The coding order and contexts of a stream's symbols (codec/modelled_symbols.h), kept per
// stream kind: the blocks of a segment share their shape, so the last plan of each kind is
// reused. An object of its own, owned by whoever codes blocks (codecs keep no global state).
#pragma once

#include <array>
#include <cstddef>

#include "codec/modelled_symbols.h"
#include "codec/pga/streams.h"

namespace mocarc::codec::pga {

class SymbolPlans {
 public:
  // A stream's plan over n samples: the root's section holds its position pyramid, then its
  // orientation's. The reference stays valid until the next call for that stream kind.
  const SymbolPlan& of(const StreamLayout& s, std::size_t n, int dropped);

 private:
  struct Cached {
    int dimension = -1;
    std::size_t samples = 0;
    int dropped = -1;
    SymbolPlan plan;
  };
  std::array<Cached, kStreamKinds> cache_;
};

}  // namespace mocarc::codec::pga
