// Binary VTK values: loading one of any number type and byte order, and converting runs of them to
// int64_t or double in a tight loop. The lowest layer of the array decoder (array_cursor.h).
// Internal to the readers.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "common/io/reader_support.h"

namespace tessera::reader {

// Loads a T stored at p with the given byte order (unaligned access is fine).
template <typename T>
inline T loadValue(const unsigned char* p, bool swap) {
  if constexpr (sizeof(T) == 1) {
    T v;
    std::memcpy(&v, p, 1);
    return v;
  } else {
    using U =
        std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>;
    U u;
    std::memcpy(&u, p, sizeof(U));
    if (swap) {
      if constexpr (sizeof(U) == 2) u = __builtin_bswap16(u);
      if constexpr (sizeof(U) == 4) u = __builtin_bswap32(u);
      if constexpr (sizeof(U) == 8) u = __builtin_bswap64(u);
    }
    T v;
    std::memcpy(&v, &u, sizeof(T));
    return v;
  }
}

inline constexpr bool kHostBigEndian = std::endian::native == std::endian::big;

// Calls f(i, value) for the n values of type t at src, value being int64_t for integer types (uint64
// values above 2^63 wrap negative, which every caller rejects as an index/type) and double for floats.
// The switch sits outside the loop so each instantiation is a tight conversion loop.
template <typename F>
void forEachBinaryValue(const unsigned char* src, size_t n, ValueType t, bool big_endian, F&& f) {
  const bool swap = big_endian != kHostBigEndian;
  auto loop = [&](auto tag) {
    using T = decltype(tag);
    for (size_t i = 0; i < n; ++i) {
      const T v = loadValue<T>(src + i * sizeof(T), swap);
      if constexpr (std::is_floating_point_v<T>)
        f(i, double(v));
      else
        f(i, int64_t(v));
    }
  };
  switch (t) {
    case ValueType::Int8:
      loop(int8_t{});
      break;
    case ValueType::UInt8:
      loop(uint8_t{});
      break;
    case ValueType::Int16:
      loop(int16_t{});
      break;
    case ValueType::UInt16:
      loop(uint16_t{});
      break;
    case ValueType::Int32:
      loop(int32_t{});
      break;
    case ValueType::UInt32:
      loop(uint32_t{});
      break;
    case ValueType::Int64:
      loop(int64_t{});
      break;
    case ValueType::UInt64:
      loop(uint64_t{});
      break;
    case ValueType::Float32:
      loop(float{});
      break;
    case ValueType::Float64:
      loop(double{});
      break;
  }
}

}  // namespace tessera::reader
