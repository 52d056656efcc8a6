// Streaming base64 decoding as VTK XML writes it: VTK encodes a block header and its data as separate
// base64 runs, each padded with '=', so padding ends a quantum and decoding continues with the next
// character. Whitespace is skipped.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tessera {

class Base64Reader {
 public:
  // Decoding of [begin, end), resuming with the partial quantum (acc, bits) of an earlier reader.
  Base64Reader(const char* begin, const char* end, uint32_t acc = 0, int bits = 0)
      : p_(begin), end_(end), acc_(acc), bits_(bits) {}

  // Decodes n bytes into out. False if the text ends first or holds a character that is not base64
  // (then badCharacter() points at it).
  bool read(size_t n, unsigned char* out) {
    size_t k = 0;
    while (k < n) {
      if (p_ == end_) return false;
      const char c = *p_++;
      const int v = value(c);
      if (v >= 0) {
        acc_ = (acc_ << 6) | uint32_t(v);
        bits_ += 6;
        if (bits_ >= 8) {
          bits_ -= 8;
          out[k++] = static_cast<unsigned char>(acc_ >> bits_);
          acc_ &= (1u << bits_) - 1;
        }
      } else if (c == '=') {
        acc_ = 0;
        bits_ = 0;
      } else if (!(c == ' ' || c == '\n' || c == '\r' || c == '\t')) {
        bad_ = p_ - 1;
        return false;
      }
    }
    return true;
  }
  const char* position() const { return p_; }
  const char* badCharacter() const { return bad_; }
  size_t charsLeft() const { return size_t(end_ - p_); }
  // The partial quantum, to resume decoding in another reader.
  uint32_t pendingBits() const { return acc_; }
  int pendingBitCount() const { return bits_; }

 private:
  static int value(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  }
  const char* p_;
  const char* end_;
  const char* bad_ = nullptr;
  uint32_t acc_ = 0;
  int bits_ = 0;
};

}  // namespace tessera
