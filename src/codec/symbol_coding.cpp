#include "codec/symbol_coding.h"

#include <limits>
#include <optional>
#include <string>

#include "codec/entropy.h"

namespace mocarc::codec {

namespace {

constexpr std::uint8_t kZstdMagic[4] = {0x28, 0xB5, 0x2F, 0xFD};  // 0xFD2FB528, little-endian

Status parse_varints(ByteView raw, std::size_t count, std::vector<std::int32_t>& symbols,
                     std::string_view what) {
  ByteReader r(raw, std::string(what));
  symbols.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::int64_t v = 0;
    if (!r.svarint(v)) return r.error();
    if (v < std::numeric_limits<std::int32_t>::min() ||
        v > std::numeric_limits<std::int32_t>::max()) {
      r.fail("symbol out of range");
      return r.error();
    }
    symbols[i] = static_cast<std::int32_t>(v);
  }
  if (!r.at_end()) {
    r.fail("trailing bytes after " + std::to_string(count) + " symbols");
    return r.error();
  }
  return Status::success();
}

Bytes zigzag_varints(std::span<const std::int32_t> symbols) {
  ByteWriter raw;
  for (std::int32_t s : symbols) raw.svarint(s);
  return raw.buffer();
}

// The zstd frame of `raw` without its magic number, when that is smaller than `raw` (short
// sections, where a frame's own header costs more than it saves, stay as they are).
std::optional<Bytes> zstd_body_if_smaller(const Bytes& raw, int zstd_level) {
  if (raw.size() <= 8) return std::nullopt;
  const Bytes packed = zstd_compress(raw, zstd_level);
  if (packed.size() < sizeof kZstdMagic || packed.size() - sizeof kZstdMagic >= raw.size())
    return std::nullopt;
  return Bytes(packed.begin() + sizeof kZstdMagic, packed.end());
}

Status parse_zstd_body(ByteView body, std::size_t count, std::vector<std::int32_t>& symbols,
                       std::string_view what) {
  Bytes frame(kZstdMagic, kZstdMagic + sizeof kZstdMagic);
  frame.insert(frame.end(), body.begin(), body.end());
  // A 32-bit zigzag varint takes at most 5 bytes.
  auto raw = zstd_decompress(frame, count * 5, what);
  if (!raw) return raw.error();
  return parse_varints(*raw, count, symbols, what);
}

enum SectionMode : std::uint64_t { kRawVarints = 0, kZstd = 1, kModelled = 2 };

constexpr int kFastZstdLevel = 1;
constexpr double kZstdHope = 1.25;

}  // namespace

void write_symbols(std::span<const std::int32_t> symbols, int zstd_level, ByteWriter& out) {
  const Bytes raw = zigzag_varints(symbols);
  const Bytes packed = raw.empty() ? Bytes{} : zstd_compress(raw, zstd_level);
  out.varint(packed.size());
  out.bytes(packed);
}

void write_section(std::span<const std::int32_t> symbols, int zstd_level, const SymbolPlan* plan,
                   ByteWriter& out) {
  const Bytes varints = zigzag_varints(symbols);
  // The smallest coding other than the varints themselves, when there is one.
  std::optional<Bytes> coded;
  SectionMode mode = kRawVarints;
  const auto best_size = [&] { return coded ? coded->size() : varints.size(); };
  const auto offer = [&](Bytes candidate, SectionMode candidate_mode) {
    if (candidate.size() >= best_size()) return;
    coded = std::move(candidate);
    mode = candidate_mode;
  };
  // zstd at a high level is slow, and beside the modelled code it seldom wins (no section of the
  // corpus at 1 cm): it is tried only where a fast zstd comes within kZstdHope of the best.
  bool try_zstd = true;
  if (plan != nullptr && plan->size() == symbols.size() && !symbols.empty()) {
    offer(encode_modelled(symbols, *plan), kModelled);
    if (zstd_level > kFastZstdLevel) {
      const auto fast = zstd_body_if_smaller(varints, kFastZstdLevel);
      try_zstd = fast && static_cast<double>(fast->size()) < kZstdHope * best_size();
    }
  }
  if (try_zstd) {
    if (auto body = zstd_body_if_smaller(varints, zstd_level)) offer(std::move(*body), kZstd);
  }
  const Bytes& best = coded ? *coded : varints;
  out.varint((best.size() << 2) | mode);
  out.bytes(best);
}

Status read_section(ByteReader& in, std::size_t count,
                    const std::function<const SymbolPlan&()>& plan,
                    std::vector<std::int32_t>& symbols, std::string_view what) {
  std::uint64_t head = 0;
  ByteView body;
  if (!in.varint(head) || !in.bytes(head >> 2, body)) return in.error();
  switch (head & 3) {
    case kRawVarints:
      return parse_varints(body, count, symbols, what);
    case kZstd:
      return parse_zstd_body(body, count, symbols, what);
    case kModelled: {
      const SymbolPlan& p = plan();
      if (p.size() != count) {
        return make_error(ErrorCode::kCorrupt,
                          std::string(what) + ": symbol plan does not fit its section");
      }
      return decode_modelled(body, p, symbols, what);
    }
    default:
      return make_error(ErrorCode::kCorrupt,
                        std::string(what) + ": unknown section mode " + std::to_string(head & 3));
  }
}

Status skip_section(ByteReader& in) {
  std::uint64_t head = 0;
  ByteView body;
  if (!in.varint(head) || !in.bytes(head >> 2, body)) return in.error();
  return Status::success();
}

Status read_symbols(ByteReader& in, std::size_t count, std::vector<std::int32_t>& symbols,
                    std::string_view what) {
  std::uint64_t packed_size = 0;
  ByteView packed;
  if (!in.varint(packed_size) || !in.bytes(packed_size, packed)) return in.error();
  symbols.resize(count);
  if (count == 0) {
    if (packed_size != 0)
      return make_error(ErrorCode::kCorrupt, std::string(what) + ": symbols where none belong");
    return Status::success();
  }
  // A 32-bit zigzag varint takes at most 5 bytes.
  auto raw = zstd_decompress(packed, count * 5, what);
  if (!raw) return raw.error();
  return parse_varints(*raw, count, symbols, what);
}

}  // namespace mocarc::codec
