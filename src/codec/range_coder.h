// An adaptive binary range coder: each bit is coded with a probability that follows the bits
// seen so far in its context, so a skewed stream costs close to its entropy (a zero that is 95%
// likely costs 0.07 bits, where a Huffman code spends at least one). The arithmetic is the
// classic carry-propagating range coder with 32-bit range and 12-bit probabilities.
#pragma once

#include <cstdint>

#include "core/bytes.h"

namespace mocarc::codec {

// The probability that the next bit of a context is 0, in 1/4096, adapted after every bit.
class BitModel {
 public:
  std::uint32_t p0() const { return p0_; }
  void update(int bit) {
    if (bit == 0) {
      p0_ += (kOne - p0_) >> kRate;
    } else {
      p0_ -= p0_ >> kRate;
    }
  }

  static constexpr int kBits = 12;
  static constexpr std::uint32_t kOne = 1u << kBits;

 private:
  static constexpr int kRate = 4;  // adapts by 1/16 of the distance per bit
  std::uint16_t p0_ = kOne / 2;
};

class RangeEncoder {
 public:
  void bit(BitModel& model, int bit);
  // `count` (at most 24) raw bits of `value`, most significant first, each at probability 1/2.
  void direct_bits(std::uint32_t value, int count);
  // The coded bytes. Trailing zero bytes are left out: the decoder reads past the end as zeros.
  Bytes finish();

 private:
  void shift_low();

  std::uint64_t low_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  std::uint8_t cache_ = 0;
  std::uint64_t cache_size_ = 1;
  bool first_ = true;  // the first byte out is always 0 and is not stored
  Bytes out_;
};

class RangeDecoder {
 public:
  explicit RangeDecoder(ByteView data);
  int bit(BitModel& model);
  std::uint32_t direct_bits(int count);

 private:
  std::uint8_t next();

  ByteView data_;
  std::size_t pos_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  std::uint32_t code_ = 0;
};

}  // namespace mocarc::codec
