// The transfer function's colour as a table, for projection: every particle needs its 8-bit colour,
// and a table lookup costs a few instructions where TransferFunction::colorAt searches the points and
// interpolates. 8192 entries over the colour points' span; the packed 8-bit value of an entry is the
// exact colour at its scalar, so a particle's colour differs from the exact one only where its scalar
// lies within half an entry (span / 16384) of an 8-bit rounding boundary or a colour step.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/model/subpixel_buffer.h"
#include "common/model/transfer_function.h"

namespace tessera {

class ColorTable {
 public:
  static constexpr int kEntries = 8192;

  explicit ColorTable(const TransferFunction& tf) {
    s0_ = tf.color.front().s;
    const double s1 = tf.color.back().s;
    scale_ = s1 > s0_ ? double(kEntries - 1) / (s1 - s0_) : 0.0;
    table_.resize(kEntries);
    for (int i = 0; i < kEntries; ++i)
      table_[size_t(i)] = packRgb(tf.colorAt(scale_ > 0 ? s0_ + i / scale_ : s0_));
    nan_ = packRgb(tf.colorAt(NAN));
  }

  // The colour at scalar s, 0x00RRGGBB (outside the points: the end colours, as colorAt).
  uint32_t at(double s) const {
    const double x = (s - s0_) * scale_ + 0.5;
    if (!(x >= 0)) return std::isnan(s) ? nan_ : table_.front();
    if (x >= double(kEntries - 1)) return table_.back();
    return table_[size_t(x)];
  }

 private:
  double s0_ = 0, scale_ = 0;
  std::vector<uint32_t> table_;
  uint32_t nan_ = 0;
};

}  // namespace tessera
