// Entropy coding of integer symbol arrays (quantised pyramid coefficients and the like): zigzag
// varints, then one zstd frame. The count is known to the decoder from the stream's header, so
// it bounds the decompressed size.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "codec/modelled_symbols.h"
#include "core/bytes.h"
#include "core/error.h"

namespace mocarc::codec {

// Appends the coded symbols to `out` (varint byte length first).
void write_symbols(std::span<const std::int32_t> symbols, int zstd_level, ByteWriter& out);

// Reads exactly `count` symbols written by write_symbols.
Status read_symbols(ByteReader& in, std::size_t count, std::vector<std::int32_t>& symbols,
                    std::string_view what);

// The PGA block's section coding: one varint holds the byte length and a two-bit mode, then the
// zigzag varints as they are (mode 0), as a zstd frame without its magic number (1), or the
// symbols context-modelled by `plan` (2, codec/modelled_symbols.h); the writer keeps the
// smallest. Without a plan the writer does not try mode 2; with one, it tries zstd at
// `zstd_level` only where zstd at a fast level comes within 25% of the best.
void write_section(std::span<const std::int32_t> symbols, int zstd_level, const SymbolPlan* plan,
                   ByteWriter& out);
// Reads exactly `count` symbols; `plan` (of `count` symbols) is asked for only by a modelled
// section.
Status read_section(ByteReader& in, std::size_t count,
                    const std::function<const SymbolPlan&()>& plan,
                    std::vector<std::int32_t>& symbols, std::string_view what);
// Skips the section at `in`'s position.
Status skip_section(ByteReader& in);

}  // namespace mocarc::codec
