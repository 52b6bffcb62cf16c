// Entropy coding of integer symbol arrays (quantised pyramid coefficients and the like): zigzag
// varints, then one zstd frame. The count is known to the decoder from the stream's header, so
// it bounds the decompressed size.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec {

// Appends the coded symbols to `out` (varint byte length first).
void write_symbols(std::span<const std::int32_t> symbols, int zstd_level, ByteWriter& out);

// Reads exactly `count` symbols written by write_symbols.
Status read_symbols(ByteReader& in, std::size_t count, std::vector<std::int32_t>& symbols,
                    std::string_view what);

// The block format's section coding: one varint holds the byte length and a mode bit, then the
// zigzag varints either as they are (short sections, where a zstd frame's own header would cost
// more than it saves) or as a zstd frame without its 4-byte magic number.
void write_symbols_compact(std::span<const std::int32_t> symbols, int zstd_level, ByteWriter& out);
Status read_symbols_compact(ByteReader& in, std::size_t count, std::vector<std::int32_t>& symbols,
                            std::string_view what);

}  // namespace mocarc::codec
