// The one decoder of VTK array values, used by whole reads and cell-range reads of every format:
// sequential, skippable reading of one typed array of a mapped file in any of its encodings: ASCII
// text, raw bytes (either byte order), base64, and compressed blocks (vtkZLibDataCompressor,
// vtkLZ4DataCompressor, vtkLZMADataCompressor; raw or base64) behind a UInt32/UInt64 block header.
// Only one decoded chunk (one compressed block, or a few KiB of base64) is held at a time, so arrays
// of any size are walked in memory that does not grow with the file. Internal to the readers.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/io/detail/binary_values.h"
#include "common/io/detail/compressor.h"
#include "common/io/reader_support.h"

namespace tessera::reader {

class ArrayCursor {
 public:
  // How binary bytes are stored.
  struct Binary {
    bool big_endian = false;
    bool base64 = false;
    // VTK XML block header: none (legacy files), or a UInt32/UInt64 byte count or compression header.
    bool has_header = false;
    bool header64 = false;
    Compressor compressor = Compressor::None;  // only with a header
  };

  // n values of type t written as text in [begin, end) of the file. Errors name the line.
  static ArrayCursor text(const MappedFile& file, size_t begin, size_t end, ValueType t, uint64_t n,
                          std::string what);
  // n values of type t encoded from file offset begin up to end. Checks the block header (declared
  // sizes against n, truncation, corrupt compression headers) before anything else is read. Errors
  // name the byte offset.
  static ArrayCursor binary(const MappedFile& file, size_t begin, size_t end, ValueType t, uint64_t n,
                            const Binary& encoding, std::string what);

  uint64_t size() const { return n_; }
  uint64_t position() const { return next_; }
  ValueType type() const { return type_; }
  // Moves forward to value i (i >= position(), i <= size()). Compressed blocks before it are not
  // decompressed and raw bytes before it are not touched; text before it is tokenized, not parsed.
  void skipTo(uint64_t i);
  // The next value as an integer (floats truncated, as the whole-file readers convert them) or as a
  // double (integers converted). Float32 text is rounded to float, as the binary value would be.
  int64_t nextInt();
  double nextReal();
  // Calls f(i, value) for every value from position() to the end, value being int64_t for integer
  // types and double for floats (converted as nextInt/nextReal do). The type switch sits outside the
  // loop, so whole reads run a tight conversion loop per chunk. f reports a problem with value i
  // through failAt(i, ...).
  template <typename F>
  void forEachRemaining(F&& f);

  // Throws an InputError located at the value read last (its line, or its byte offset when it is
  // known exactly, else the array's data offset and the value's index).
  [[noreturn]] void fail(const std::string& message) const;
  // The same for value i, inside forEachRemaining (text: i must be the value read last).
  [[noreturn]] void failAt(uint64_t i, const std::string& message) const;
  const std::string& what() const { return what_; }
  // Text cursors: the file offset just past the last value read or skipped, where the text that
  // follows the array begins.
  size_t textEnd() const { return size_t(p_ - file_->data()); }

 private:
  ArrayCursor(const MappedFile& file, ValueType t, uint64_t n, std::string what)
      : file_(&file), type_(t), n_(n), what_(std::move(what)) {}

  // Binary: makes bytes [b, b + size) of the decoded array addressable; returns a pointer to them.
  const unsigned char* bytesAt(uint64_t b, size_t size);
  bool loadNextChunk();  // decodes the chunk after the current one; false at the end of the data
  void readEncoded(size_t n, unsigned char* out);  // base64 or raw bytes from the source, checked
  const unsigned char* readRaw(size_t n);
  uint64_t headerWord();
  uint64_t blockSize(uint64_t k) const { return (k + 1 == nblocks_ && last_) ? last_ : block_; }
  void dropConsumedPages();
  [[noreturn]] void failAtByte(size_t offset, const std::string& message) const;
  [[noreturn]] void failEndOfText() const;
  [[noreturn]] void failDataEnds() const;
  std::string_view nextToken();
  int64_t parseInt(std::string_view tok) const;
  double parseReal(std::string_view tok) const;

  const MappedFile* file_;
  ValueType type_;
  uint64_t n_;
  std::string what_;
  uint64_t next_ = 0;  // index of the next value
  bool ascii_ = false;

  // ASCII state.
  const char* p_ = nullptr;
  const char* end_ = nullptr;
  const char* token_ = nullptr;  // the value read last

  // Binary state.
  Binary enc_;
  size_t data_offset_ = 0;  // file offset where the encoded data (after the header) begins
  bool exact_ = false;      // raw, uncompressed: value i sits at data_offset_ + i * size
  const char* src_ = nullptr;
  const char* src_end_ = nullptr;
  // base64 decoding state (VTK pads header and data separately: '=' ends a quantum).
  uint32_t acc_ = 0;
  int bits_ = 0;
  // Compressed blocks.
  uint64_t nblocks_ = 0, block_ = 0, last_ = 0, next_block_ = 0;
  std::vector<uint64_t> csize_;
  // The decoded chunk: bytes [chunk_begin_, chunk_begin_ + chunk_size_) of the array.
  std::vector<unsigned char> buffer_, scratch_;
  const unsigned char* chunk_ = nullptr;
  uint64_t chunk_begin_ = 0, chunk_size_ = 0;
  uint64_t total_bytes_ = 0;
  unsigned char straddle_[8];
  const char* released_ = nullptr;  // file pages before this were handed back to the kernel
};

template <typename F>
void ArrayCursor::forEachRemaining(F&& f) {
  if (ascii_) {
    const bool real = isFloat(type_);
    while (next_ < n_) {
      const std::string_view tok = nextToken();
      if (tok.empty()) failEndOfText();
      const uint64_t i = next_++;
      if (real)
        f(i, parseReal(tok));
      else
        f(i, parseInt(tok));
    }
    return;
  }
  const size_t sz = valueSize(type_);
  while (next_ < n_) {
    const uint64_t b = next_ * sz;
    const unsigned char* src;
    uint64_t count;
    if (exact_) {
      src = chunk_ + b;
      count = n_ - next_;
    } else {
      while (b >= chunk_begin_ + chunk_size_)
        if (!loadNextChunk()) failDataEnds();
      count = std::min<uint64_t>((chunk_begin_ + chunk_size_ - b) / sz, n_ - next_);
      if (count == 0) {
        src = bytesAt(b, sz);  // one value across two chunks
        count = 1;
      } else {
        src = chunk_ + (b - chunk_begin_);
      }
    }
    const uint64_t base = next_;
    next_ += count;
    forEachBinaryValue(src, size_t(count), type_, enc_.big_endian, [&](size_t k, auto v) { f(base + k, v); });
  }
}

}  // namespace tessera::reader
