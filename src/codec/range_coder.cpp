#include "codec/range_coder.h"

namespace mocarc::codec {

void RangeEncoder::direct_bits(std::uint32_t value, int count) {
  for (int i = count - 1; i >= 0; --i) {
    range_ >>= 1;
    if ((value >> i) & 1u) low_ += range_;
    normalise();
  }
}

// Bytes leave through a one-byte cache and a count of pending 0xFF bytes, so that a carry out
// of `low_` can still reach bytes already decided.
void RangeEncoder::shift_low() {
  if (static_cast<std::uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
    const auto carry = static_cast<std::uint8_t>(low_ >> 32);
    std::uint8_t pending = cache_;
    do {
      if (first_) {
        first_ = false;
      } else {
        out_.push_back(static_cast<std::uint8_t>(pending + carry));
      }
      pending = 0xFF;
    } while (--cache_size_ != 0);
    cache_ = static_cast<std::uint8_t>(low_ >> 24);
  }
  ++cache_size_;
  low_ = (low_ & 0x00FFFFFFu) << 8;
}

Bytes RangeEncoder::finish() {
  for (int i = 0; i < 5; ++i) shift_low();
  while (!out_.empty() && out_.back() == 0) out_.pop_back();
  Bytes done = std::move(out_);
  out_.clear();
  return done;
}

RangeDecoder::RangeDecoder(ByteView data) : data_(data) {
  for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next();
}

std::uint32_t RangeDecoder::direct_bits(int count) {
  std::uint32_t value = 0;
  for (int i = 0; i < count; ++i) {
    range_ >>= 1;
    const std::uint32_t bit = code_ >= range_ ? 1u : 0u;
    if (bit) code_ -= range_;
    value = (value << 1) | bit;
    normalise();
  }
  return value;
}

}  // namespace mocarc::codec
