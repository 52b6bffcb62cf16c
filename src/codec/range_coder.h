// An adaptive binary range coder: each bit is coded with a probability that follows the bits
// seen so far in its context, so a skewed stream costs close to its entropy (a zero that is 95%
// likely costs 0.07 bits, where a Huffman code spends at least one). The arithmetic is the
// classic carry-propagating range coder with 32-bit range; the probability model (below) holds
// 15 bits.
#pragma once

#include <array>
#include <cstdint>

#include "core/bytes.h"

namespace mocarc::codec {

inline constexpr std::uint32_t kRangeTop = 1u << 24;  // the range is renormalised below this

// The probability that the next bit of a context is 0, adapted after every bit: 15 bits that
// move 1/(n + 2) of the way at the n-th bit (n from 0), until the step reaches 1/32. Until then
// p0 is the Krichevsky-Trofimov estimate (zeros + 1/2) / (bits + 1); after, it forgets
// exponentially. The few bits of a short section do not pay for a slow start (docs/codec.md,
// "Entropy coding of the symbols"). The range coder takes any model with kBits, p0() and
// update().
class CountingBitModel {
 public:
  static constexpr int kBits = 15;
  static constexpr std::uint32_t kOne = 1u << kBits;

  std::uint32_t p0() const { return p0_; }
  void update(int bit) {
    // p0 += (target - p0) / (n + 2), as a multiply by a 16-bit reciprocal.
    const std::uint32_t reciprocal = kReciprocals[seen_];
    if (bit == 0) {
      p0_ += ((kOne - p0_) * reciprocal) >> 16;
    } else {
      p0_ -= (p0_ * reciprocal) >> 16;
    }
    if (seen_ + 1 < kSteps) ++seen_;
  }

 private:
  // Divisors 2 .. 32. A step moves at most half the way, so p0 stays within [1, kOne - 1] and
  // neither outcome's range is ever empty; the 1/32 step stops moving p0 within about 31 of
  // either end.
  static constexpr int kSteps = 31;
  // kReciprocals[n] = 2^16 / (n + 2).
  static constexpr std::array<std::uint32_t, kSteps> kReciprocals = [] {
    std::array<std::uint32_t, kSteps> r{};
    for (int n = 0; n < kSteps; ++n) r[n] = (1u << 16) / static_cast<std::uint32_t>(n + 2);
    return r;
  }();
  std::uint16_t p0_ = kOne / 2;
  std::uint8_t seen_ = 0;
};

class RangeEncoder {
 public:
  template <class Model>
  void bit(Model& model, int bit) {
    const std::uint32_t bound = (range_ >> Model::kBits) * model.p0();
    if (bit == 0) {
      range_ = bound;
    } else {
      low_ += bound;
      range_ -= bound;
    }
    model.update(bit);
    normalise();
  }
  // `count` (at most 24) raw bits of `value`, most significant first, each at probability 1/2.
  void direct_bits(std::uint32_t value, int count);
  // The coded bytes. Trailing zero bytes are left out: the decoder reads past the end as zeros.
  Bytes finish();

 private:
  void normalise() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shift_low();
    }
  }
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
  template <class Model>
  int bit(Model& model) {
    const std::uint32_t bound = (range_ >> Model::kBits) * model.p0();
    int bit;
    if (code_ < bound) {
      range_ = bound;
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      bit = 1;
    }
    model.update(bit);
    normalise();
    return bit;
  }
  std::uint32_t direct_bits(int count);

 private:
  void normalise() {
    while (range_ < kRangeTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
  }
  std::uint8_t next() { return pos_ < data_.size() ? data_[pos_++] : 0; }

  ByteView data_;
  std::size_t pos_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  std::uint32_t code_ = 0;
};

}  // namespace mocarc::codec
