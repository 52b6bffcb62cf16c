// Bounded little-endian byte writer and reader for stored formats. The reader never reads past
// its end: every accessor reports truncation instead.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace mocarc {

using ByteView = std::span<const std::uint8_t>;
using Bytes = std::vector<std::uint8_t>;

class ByteWriter {
 public:
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { put_le(v, 2); }
  void u32(std::uint32_t v) { put_le(v, 4); }
  void u64(std::uint64_t v) { put_le(v, 8); }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    u64(bits);
  }
  void f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, 4);
    u32(bits);
  }
  // LEB128 unsigned varint.
  void varint(std::uint64_t v) {
    while (v >= 0x80) {
      out_.push_back(static_cast<std::uint8_t>(v | 0x80));
      v >>= 7;
    }
    out_.push_back(static_cast<std::uint8_t>(v));
  }
  // Zigzag-mapped signed varint: small magnitudes of either sign stay short.
  void svarint(std::int64_t v) {
    varint((static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63));
  }
  void bytes(ByteView b) { out_.insert(out_.end(), b.begin(), b.end()); }
  void string(std::string_view s) {
    varint(s.size());
    out_.insert(out_.end(), s.begin(), s.end());
  }

  Bytes& buffer() { return out_; }
  Bytes take() { return std::move(out_); }
  std::size_t size() const { return out_.size(); }

 private:
  void put_le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  Bytes out_;
};

class ByteReader {
 public:
  // `what` names the structure being read, for error messages.
  ByteReader(ByteView data, std::string what) : data_(data), what_(std::move(what)) {}

  bool u8(std::uint8_t& v) { return get_le(v, 1); }
  bool u16(std::uint16_t& v) { return get_le(v, 2); }
  bool u32(std::uint32_t& v) { return get_le(v, 4); }
  bool u64(std::uint64_t& v) { return get_le(v, 8); }
  bool f64(double& v) {
    std::uint64_t bits = 0;  // set by u64; 0 quiets GCC 12 (-Wmaybe-uninitialized) when inlined
    if (!u64(bits)) return false;
    std::memcpy(&v, &bits, 8);
    return true;
  }
  bool f32(float& v) {
    std::uint32_t bits = 0;
    if (!u32(bits)) return false;
    std::memcpy(&v, &bits, 4);
    return true;
  }
  bool varint(std::uint64_t& v) {
    v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= data_.size()) return fail("truncated varint");
      const std::uint8_t b = data_[pos_++];
      v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if ((b & 0x80) == 0) return true;
    }
    return fail("varint longer than 10 bytes");
  }
  bool svarint(std::int64_t& v) {
    std::uint64_t u;
    if (!varint(u)) return false;
    v = static_cast<std::int64_t>((u >> 1) ^ (~(u & 1) + 1));
    return true;
  }
  bool bytes(std::size_t n, ByteView& out) {
    if (n > remaining())
      return fail("truncated: needs " + std::to_string(n) + " bytes, has " +
                  std::to_string(remaining()));
    out = data_.subspan(pos_, n);
    pos_ += n;
    return true;
  }
  bool string(std::string& s, std::size_t max_len) {
    std::uint64_t n;
    if (!varint(n)) return false;
    if (n > max_len) return fail("string length " + std::to_string(n) + " over the cap");
    ByteView b;
    if (!bytes(n, b)) return false;
    s.assign(b.begin(), b.end());
    return true;
  }

  std::size_t remaining() const { return data_.size() - pos_; }
  std::size_t position() const { return pos_; }
  bool at_end() const { return pos_ == data_.size(); }

  // The first failure, as a corrupt-data error naming the structure and the offset.
  Error error() const {
    return make_error(ErrorCode::kCorrupt,
                      what_ + ": at byte " + std::to_string(fail_pos_) + ": " +
                          (fail_message_.empty() ? "malformed" : fail_message_));
  }
  bool fail(std::string message) {
    if (fail_message_.empty()) {
      fail_message_ = std::move(message);
      fail_pos_ = pos_;
    }
    return false;
  }

 private:
  template <typename T>
  bool get_le(T& v, int n) {
    if (remaining() < static_cast<std::size_t>(n)) return fail("truncated");
    std::uint64_t x = 0;
    for (int i = 0; i < n; ++i) x |= static_cast<std::uint64_t>(data_[pos_ + i]) << (8 * i);
    pos_ += n;
    v = static_cast<T>(x);
    return true;
  }

  ByteView data_;
  std::string what_;
  std::size_t pos_ = 0;
  std::string fail_message_;
  std::size_t fail_pos_ = 0;
};

}  // namespace mocarc
