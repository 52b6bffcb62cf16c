// A block blob (docs/format.md): a section per stream, each raw varints, zstd or
// context-modelled symbols (codec/symbol_coding.h), whichever is smallest.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "codec/codec.h"
#include "codec/pga/streams.h"
#include "codec/pga/symbol_plans.h"
#include "codec/pga_codec.h"
#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec::pga {

// One blob per block, every stream a section of its own (so that reports can say which stream
// holds which bytes). With `plans`, a section may be context-modelled: the encoder asks for that
// only on its final encodings, since it costs more time than zstd.
Bytes write_block(std::uint32_t first, std::uint32_t count,
                  const std::vector<StreamLayout>& streams,
                  const std::vector<std::vector<std::int32_t>>& symbols, int zstd_level,
                  int dropped, SymbolPlans* plans);

// The symbols of every stream of the block at frame `bf` (n frames), indexed by StreamId.
Status block_symbols(std::span<const BlockRef> blocks, std::size_t bf, std::size_t n,
                     const std::vector<StreamLayout>& streams, int dropped, SymbolPlans& plans,
                     std::vector<std::vector<std::int32_t>>& symbols);

// The bytes of a block blob by stream (PgaCodec::block_stream_bytes).
Result<std::vector<StreamBytes>> block_stream_bytes(ByteView block);

}  // namespace mocarc::codec::pga
