#include "codec/pga/blocks.h"

#include <string>

#include "codec/pga/format.h"
#include "codec/symbol_coding.h"
#include "core/blob.h"

namespace mocarc::codec::pga {

Bytes write_block(std::uint32_t first, std::uint32_t count,
                  const std::vector<StreamLayout>& streams,
                  const std::vector<std::vector<std::int32_t>>& symbols, int zstd_level,
                  int dropped, SymbolPlans* plans) {
  ByteWriter w;
  w.varint(first);
  w.varint(count);
  w.u8(stream_mask(streams));
  for (const StreamLayout& s : streams)
    write_section(symbols[s.id], zstd_level, plans ? &plans->of(s, count, dropped) : nullptr, w);
  return frame_blob(BlobKind::kPgaBlock, kPgaFormatVersion, w.buffer());
}

Status block_symbols(std::span<const BlockRef> blocks, std::size_t bf, std::size_t n,
                     const std::vector<StreamLayout>& streams, int dropped, SymbolPlans& plans,
                     std::vector<std::vector<std::int32_t>>& symbols) {
  symbols.assign(kStreamKinds, {});
  const std::string where = "pga block at frame " + std::to_string(bf);
  const BlockRef* found = nullptr;
  for (const BlockRef& b : blocks) {
    if (b.first_frame == bf && b.stream == kPgaBlockStream) {
      if (found) return corrupt(where + ": stored twice");
      found = &b;
    }
  }
  if (!found) return corrupt(where + ": missing");
  auto opened = open_current(found->payload, BlobKind::kPgaBlock, where);
  if (!opened) return opened.error();
  ByteReader r(opened->payload, where);
  std::uint64_t block_start = 0, block_count = 0;
  std::uint8_t mask = 0;
  if (!r.varint(block_start) || !r.varint(block_count) || !r.u8(mask)) return r.error();
  if (block_start != bf || block_count != n)
    return corrupt(where + ": its header does not match its place");
  if (mask != stream_mask(streams))
    return corrupt(where + ": holds other streams than its segment");
  for (const StreamLayout& stream : streams) {
    MOCARC_RETURN_IF_ERROR(read_section(
        r, stream_symbol_count(stream, n, dropped),
        [&]() -> const SymbolPlan& { return plans.of(stream, n, dropped); }, symbols[stream.id],
        where + " " + kStreamNames[stream.id]));
  }
  if (!r.at_end()) return corrupt(where + ": trailing bytes");
  return Status::success();
}

Result<std::vector<StreamBytes>> block_stream_bytes(ByteView block) {
  auto opened = open_current(block, BlobKind::kPgaBlock, "pga block");
  if (!opened) return opened.error();
  ByteReader r(opened->payload, "pga block");
  std::vector<StreamBytes> out;
  std::uint64_t first = 0, count = 0;
  std::uint8_t mask = 0;
  if (!r.varint(first) || !r.varint(count) || !r.u8(mask)) return r.error();
  out.push_back({"framing", kBlobHeaderBytes + r.position()});
  for (int id = 0; id < kStreamKinds; ++id) {
    if (!(mask & (1u << id))) continue;
    const std::size_t start = r.position();
    MOCARC_RETURN_IF_ERROR(skip_section(r));
    out.push_back({kStreamNames[id], r.position() - start});
  }
  if (!r.at_end()) return corrupt("trailing bytes in a block");
  return out;
}

}  // namespace mocarc::codec::pga
