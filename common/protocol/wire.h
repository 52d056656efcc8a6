// Little-endian binary encoding of messages (docs/PROTOCOL.md): a writer that appends fixed-size fields
// and a reader that checks every read against the message's size, so a short or corrupt message is an
// error naming what was being read, never a crash.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "common/base/error.h"

namespace tessera {

class WireWriter {
 public:
  void u8(uint8_t v) { bytes_.push_back(v); }
  void u32(uint32_t v) { put(&v, 4); }
  void u64(uint64_t v) { put(&v, 8); }
  void i32(int32_t v) { put(&v, 4); }
  void f32(float v) { put(&v, 4); }
  void f64(double v) { put(&v, 8); }
  void str(const std::string& s) {
    u32(uint32_t(s.size()));
    put(s.data(), s.size());
  }
  void raw(const void* p, size_t n) { put(p, n); }
  std::vector<uint8_t>& bytes() { return bytes_; }
  std::vector<uint8_t> take() { return std::move(bytes_); }
  size_t size() const { return bytes_.size(); }

 private:
  void put(const void* p, size_t n) {
    const size_t at = bytes_.size();
    bytes_.resize(at + n);
    if (n) std::memcpy(bytes_.data() + at, p, n);
  }
  std::vector<uint8_t> bytes_;
};

class WireReader {
 public:
  // `what` names the message kind in errors ("frame spec", "tile runs", ...).
  WireReader(std::span<const uint8_t> data, const char* what) : data_(data), what_(what) {}
  uint8_t u8() { return get<uint8_t>(); }
  uint32_t u32() { return get<uint32_t>(); }
  uint64_t u64() { return get<uint64_t>(); }
  int32_t i32() { return get<int32_t>(); }
  float f32() { return get<float>(); }
  double f64() { return get<double>(); }
  std::string str() {
    const uint32_t n = u32();
    need(n);
    std::string s(reinterpret_cast<const char*>(data_.data() + at_), n);
    at_ += n;
    return s;
  }
  const uint8_t* raw(size_t n) {
    need(n);
    const uint8_t* p = data_.data() + at_;
    at_ += n;
    return p;
  }
  size_t remaining() const { return data_.size() - at_; }
  size_t offset() const { return at_; }
  // Throws unless every byte was consumed.
  void expectEnd() const {
    if (at_ != data_.size())
      throw RuntimeError(std::string("malformed ") + what_ +
                         " message: " + std::to_string(data_.size() - at_) + " trailing bytes");
  }

 private:
  void need(size_t n) const {
    if (n > data_.size() - at_)
      throw RuntimeError(std::string("malformed ") + what_ + " message: needs " + std::to_string(n) +
                         " bytes at offset " + std::to_string(at_) + ", has " +
                         std::to_string(data_.size() - at_));
  }
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::span<const uint8_t> data_;
  const char* what_;
  size_t at_ = 0;
};

}  // namespace tessera
