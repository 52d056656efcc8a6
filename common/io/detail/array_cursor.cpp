#include "common/io/detail/array_cursor.h"

#include "common/io/detail/base64.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace tessera::reader {
namespace {

// Decoded bytes per chunk of an uncompressed base64 array (a multiple of 3 and of every value size).
constexpr size_t kBase64Chunk = 3 * 16384;
// Consumed file bytes after which their pages are handed back.
constexpr size_t kDropBytes = size_t(16) << 20;

bool isSpace(char c) {
  return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v';
}

// The value at p as R (int64_t or double), converting as forEachBinaryValue does.
template <typename R>
R loadAs(const unsigned char* p, ValueType t, bool swap) {
  auto get = [&](auto tag) -> R {
    using T = decltype(tag);
    const T v = loadValue<T>(p, swap);
    if constexpr (std::is_floating_point_v<T>)
      return R(double(v));
    else
      return R(int64_t(v));
  };
  switch (t) {
    case ValueType::Int8:
      return get(int8_t{});
    case ValueType::UInt8:
      return get(uint8_t{});
    case ValueType::Int16:
      return get(int16_t{});
    case ValueType::UInt16:
      return get(uint16_t{});
    case ValueType::Int32:
      return get(int32_t{});
    case ValueType::UInt32:
      return get(uint32_t{});
    case ValueType::Int64:
      return get(int64_t{});
    case ValueType::UInt64:
      return get(uint64_t{});
    case ValueType::Float32:
      return get(float{});
    case ValueType::Float64:
      return get(double{});
  }
  return R(0);
}

}  // namespace

ArrayCursor ArrayCursor::text(const MappedFile& file, size_t begin, size_t end, ValueType t, uint64_t n,
                              std::string what) {
  ArrayCursor c(file, t, n, std::move(what));
  c.ascii_ = true;
  c.p_ = file.data() + std::min(begin, file.size());
  c.end_ = file.data() + std::min(end, file.size());
  c.released_ = c.p_;
  return c;
}

ArrayCursor ArrayCursor::binary(const MappedFile& file, size_t begin, size_t end, ValueType t, uint64_t n,
                                const Binary& encoding, std::string what) {
  ArrayCursor c(file, t, n, std::move(what));
  c.enc_ = encoding;
  if (!encoding.has_header) c.enc_.compressor = Compressor::None;
  c.src_ = file.data() + std::min(begin, file.size());
  c.src_end_ = file.data() + std::min(end, file.size());
  c.released_ = c.src_;
  c.data_offset_ = begin;
  const size_t sz = valueSize(t);
  if (n > std::numeric_limits<uint64_t>::max() / sz) c.failAtByte(begin, c.what_ + ": count too large");
  const uint64_t expected = n * sz;
  c.total_bytes_ = expected;
  auto bytesLeft = [&]() -> uint64_t {
    const auto left = uint64_t(c.src_end_ - c.src_);
    return encoding.base64 ? left / 4 * 3 + 3 : left;
  };
  auto truncated = [&](uint64_t need) {
    c.failAtByte(size_t(c.src_ - file.data()), "truncated " + c.what_ + ": expected " + std::to_string(need) +
                                                   " more bytes, the file ends first");
  };
  auto mismatch = [&](uint64_t declared) {
    c.failAtByte(begin, c.what_ + ": the data block holds " + std::to_string(declared) + " bytes, expected " +
                            std::to_string(expected) + " (" + valueTypeName(t) +
                            " values for the declared counts)");
  };
  if (c.enc_.compressor == Compressor::None) {
    if (encoding.has_header) {
      const uint64_t nbytes = c.headerWord();
      if (nbytes != expected) mismatch(nbytes);
    }
    if (expected > bytesLeft()) truncated(expected);
    if (!encoding.base64) {
      // Raw bytes: the whole array is one chunk, a view of the mapping.
      c.exact_ = true;
      c.data_offset_ = size_t(c.src_ - file.data());
      c.chunk_ = reinterpret_cast<const unsigned char*>(c.src_);
      c.chunk_size_ = expected;
    }
    return c;
  }
  // The compression header: [nblocks][block size][last block size][compressed size of each block].
  c.nblocks_ = c.headerWord();
  c.block_ = c.headerWord();
  c.last_ = c.headerWord();
  const size_t hw = encoding.header64 ? 8 : 4;
  if (c.nblocks_ > bytesLeft() / hw) truncated(c.nblocks_ * hw);
  if (c.nblocks_ > 0 && (c.block_ == 0 || c.last_ > c.block_))
    c.failAtByte(begin, c.what_ + ": corrupt compression header (block size " + std::to_string(c.block_) +
                            ", last block size " + std::to_string(c.last_) + ")");
  c.csize_.resize(c.nblocks_);
  uint64_t total_compressed = 0;
  for (auto& s : c.csize_) {
    s = c.headerWord();
    if (s > bytesLeft()) truncated(s);
    total_compressed += s;
  }
  const uint64_t ratio = maxCompressionRatio(c.enc_.compressor);
  uint64_t total = 0;
  const bool overflow =
      c.nblocks_ > 0 && (__builtin_mul_overflow(c.nblocks_ - 1, c.block_, &total) ||
                         __builtin_add_overflow(total, c.last_ ? c.last_ : c.block_, &total));
  if (overflow) mismatch(UINT64_MAX);
  if (total != expected) mismatch(total);
  if (total_compressed > bytesLeft()) truncated(total_compressed);
  if (total > ratio * total_compressed + 64 * c.nblocks_)
    c.failAtByte(begin, c.what_ + ": corrupt compression header: " + std::to_string(total_compressed) +
                            " compressed bytes cannot hold " + std::to_string(total) + " bytes");
  return c;
}

void ArrayCursor::failAtByte(size_t offset, const std::string& message) const {
  FileLoc loc = fileLoc(file_->path());
  loc.byte_offset = int64_t(offset);
  throw InputError(loc, message);
}

void ArrayCursor::fail(const std::string& message) const {
  failAt(next_ > 0 ? next_ - 1 : 0, message);
}

void ArrayCursor::failAt(uint64_t i, const std::string& message) const {
  if (ascii_) {
    FileLoc loc = fileLoc(file_->path());
    loc.line = lineOf(file_->view(), size_t((token_ ? token_ : p_) - file_->data()));
    throw InputError(loc, message);
  }
  if (exact_) failAtByte(data_offset_ + i * valueSize(type_), message);
  failAtByte(data_offset_, message + " (value " + std::to_string(i) + " of the decoded " + what_ + ")");
}

void ArrayCursor::failEndOfText() const {
  // The values of a legacy file run to its end; an XML element's text ends at its end tag.
  const std::string where =
      end_ == file_->end() ? "unexpected end of file in " + what_ : "unexpected end of the text of " + what_;
  fail(where + ": expected " + std::to_string(n_) + " values, found " + std::to_string(next_));
}

void ArrayCursor::failDataEnds() const {
  fail(what_ + ": the data ends before value " + std::to_string(next_));
}

void ArrayCursor::readEncoded(size_t n, unsigned char* out) {
  if (!enc_.base64) {
    std::memcpy(out, readRaw(n), n);
    return;
  }
  Base64Reader b64(src_, src_end_, acc_, bits_);
  const bool ok = b64.read(n, out);
  if (!ok && b64.badCharacter())
    failAtByte(size_t(b64.badCharacter() - file_->data()),
               what_ + ": invalid base64 character '" + printable({b64.badCharacter(), 1}) + "'");
  if (!ok)
    failAtByte(size_t(src_end_ - file_->data()),
               "truncated " + what_ + ": the file ends before the base64 data does");
  src_ = b64.position();
  acc_ = b64.pendingBits();
  bits_ = b64.pendingBitCount();
}

const unsigned char* ArrayCursor::readRaw(size_t n) {
  if (size_t(src_end_ - src_) < n)
    failAtByte(size_t(src_ - file_->data()),
               "truncated " + what_ + ": expected " + std::to_string(n) + " more bytes, the file ends first");
  const auto* p = reinterpret_cast<const unsigned char*>(src_);
  src_ += n;
  return p;
}

uint64_t ArrayCursor::headerWord() {
  unsigned char buf[8];
  const size_t hw = enc_.header64 ? 8 : 4;
  readEncoded(hw, buf);
  const bool swap = enc_.big_endian != kHostBigEndian;
  return enc_.header64 ? loadValue<uint64_t>(buf, swap) : loadValue<uint32_t>(buf, swap);
}

void ArrayCursor::dropConsumedPages() {
  const char* at = ascii_   ? p_
                   : exact_ ? reinterpret_cast<const char*>(chunk_) + next_ * valueSize(type_)
                            : src_;
  if (size_t(at - released_) < kDropBytes) return;
  file_->dropPages(released_, at);
  released_ = at;
}

bool ArrayCursor::loadNextChunk() {
  const uint64_t begin = chunk_begin_ + chunk_size_;
  if (begin >= total_bytes_ || exact_) return false;
  if (enc_.compressor == Compressor::None) {
    const size_t k = size_t(std::min<uint64_t>(kBase64Chunk, total_bytes_ - begin));
    buffer_.resize(k);
    readEncoded(k, buffer_.data());
    chunk_ = buffer_.data();
    chunk_begin_ = begin;
    chunk_size_ = k;
    dropConsumedPages();
    return true;
  }
  if (next_block_ >= nblocks_) return false;
  const uint64_t k = next_block_++;
  const uint64_t usize = blockSize(k);
  const char* at = src_;
  const unsigned char* src;
  if (enc_.base64) {
    scratch_.resize(csize_[k]);
    readEncoded(csize_[k], scratch_.data());
    src = scratch_.data();
  } else {
    src = readRaw(csize_[k]);
  }
  buffer_.resize(usize);
  const std::string problem =
      decompressBlock(enc_.compressor, src, size_t(csize_[k]), buffer_.data(), size_t(usize));
  if (!problem.empty()) {
    const char* kind = enc_.compressor == Compressor::ZLib  ? "zlib"
                       : enc_.compressor == Compressor::LZ4 ? "LZ4"
                                                            : "LZMA";
    failAtByte(size_t(at - file_->data()), what_ + ": " + kind + " block " + std::to_string(k) + " of " +
                                               std::to_string(nblocks_) + " does not decompress to " +
                                               std::to_string(usize) + " bytes (" + problem + ")");
  }
  chunk_ = buffer_.data();
  chunk_begin_ = begin;
  chunk_size_ = usize;
  dropConsumedPages();
  return true;
}

const unsigned char* ArrayCursor::bytesAt(uint64_t b, size_t size) {
  if (exact_) {
    if ((next_ & 0xFFFF) == 0) dropConsumedPages();
    return chunk_ + b;
  }
  while (b >= chunk_begin_ + chunk_size_)
    if (!loadNextChunk()) failDataEnds();
  if (b + size <= chunk_begin_ + chunk_size_) return chunk_ + (b - chunk_begin_);
  // A value across two chunks (compressed blocks need not be multiples of the value size).
  size_t have = size_t(chunk_begin_ + chunk_size_ - b);
  std::memcpy(straddle_, chunk_ + (b - chunk_begin_), have);
  while (have < size) {
    if (!loadNextChunk()) failDataEnds();
    const size_t take = std::min<size_t>(size - have, size_t(chunk_size_));
    std::memcpy(straddle_ + have, chunk_, take);
    have += take;
  }
  return straddle_;
}

void ArrayCursor::skipTo(uint64_t i) {
  i = std::min(i, n_);
  if (i <= next_) return;
  if (ascii_) {
    while (next_ < i) {
      if (nextToken().empty()) failEndOfText();
      ++next_;
    }
    dropConsumedPages();
    return;
  }
  if (enc_.compressor != Compressor::None) {
    // Whole blocks before the target byte are passed over without decompressing them.
    const uint64_t b = i * valueSize(type_);
    while (next_block_ < nblocks_) {
      const uint64_t start = next_block_ * block_;
      const uint64_t usize = blockSize(next_block_);
      if (start + usize > b) break;
      if (enc_.base64) {
        scratch_.resize(csize_[next_block_]);
        readEncoded(csize_[next_block_], scratch_.data());
      } else {
        readRaw(csize_[next_block_]);
      }
      chunk_ = nullptr;
      chunk_begin_ = start;
      chunk_size_ = usize;
      ++next_block_;
    }
    dropConsumedPages();
  }
  next_ = i;
}

std::string_view ArrayCursor::nextToken() {
  while (p_ < end_ && isSpace(*p_)) ++p_;
  const char* b = p_;
  while (p_ < end_ && !isSpace(*p_)) ++p_;
  token_ = b;
  return {b, size_t(p_ - b)};
}

int64_t ArrayCursor::parseInt(std::string_view tok) const {
  int64_t v = 0;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size())
    fail("expected an integer in " + what_ + ", found '" + printable(tok) + "'");
  return v;
}

double ArrayCursor::parseReal(std::string_view tok) const {
  double v = 0.0;
  const char* b = tok.data();
  const char* e = b + tok.size();
  const auto r = std::from_chars(b, e, v);
  if (r.ptr != e || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range))
    fail("expected a number in " + what_ + ", found '" + printable(tok) + "'");
  // Out-of-range values saturate to infinity (or underflow to zero), which the finiteness checks then
  // report; from_chars leaves v unset in that case.
  if (r.ec == std::errc::result_out_of_range) {
    const bool tiny = [&] {
      const char* x = b + (*b == '-' || *b == '+');
      for (; x < e && *x != 'e' && *x != 'E'; ++x) {
      }
      return x + 1 < e && x[1] == '-';
    }();
    v = tiny ? 0.0 : (*b == '-' ? -1.0 : 1.0) * HUGE_VAL;
    if (tiny && *b == '-') v = -0.0;
  }
  if (type_ == ValueType::Float32) v = double(float(v));
  return v;
}

int64_t ArrayCursor::nextInt() {
  if (next_ >= n_) fail(what_ + ": read past its " + std::to_string(n_) + " values");
  if (!ascii_) {
    const size_t sz = valueSize(type_);
    const unsigned char* p = bytesAt(next_ * sz, sz);
    ++next_;
    return loadAs<int64_t>(p, type_, enc_.big_endian != kHostBigEndian);
  }
  if (isFloat(type_)) return int64_t(nextReal());
  const auto tok = nextToken();
  if (tok.empty()) failEndOfText();
  ++next_;
  return parseInt(tok);
}

double ArrayCursor::nextReal() {
  if (next_ >= n_) fail(what_ + ": read past its " + std::to_string(n_) + " values");
  if (!ascii_) {
    const size_t sz = valueSize(type_);
    const unsigned char* p = bytesAt(next_ * sz, sz);
    ++next_;
    return loadAs<double>(p, type_, enc_.big_endian != kHostBigEndian);
  }
  if (!isFloat(type_)) return double(nextInt());
  const auto tok = nextToken();
  if (tok.empty()) failEndOfText();
  ++next_;
  return parseReal(tok);
}

}  // namespace tessera::reader
