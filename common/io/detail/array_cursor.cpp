#include "common/io/detail/array_cursor.h"

#include "common/io/detail/base64.h"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace tessera::reader {
namespace {

// zlib never expands data by more than about 1032:1 (the same bound the whole-file reader uses).
constexpr uint64_t kMaxZlibRatio = 1032;
// Decoded bytes per chunk of an uncompressed base64 array (a multiple of 3 and of every value size).
constexpr size_t kBase64Chunk = 3 * 16384;
// Consumed file bytes after which their pages are handed back.
constexpr size_t kDropBytes = size_t(16) << 20;

bool isSpace(char c) {
  return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v';
}

std::string printable(std::string_view tok) {
  std::string s;
  for (char c : tok.substr(0, 40)) s += (c >= 32 && c < 127) ? c : '?';
  if (tok.size() > 40) s += "...";
  return s;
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
  c.p_ = file.data() + begin;
  c.end_ = file.data() + std::min(end, file.size());
  c.released_ = c.p_;
  return c;
}

ArrayCursor ArrayCursor::binary(const MappedFile& file, size_t begin, size_t end, ValueType t, uint64_t n,
                                const Binary& encoding, std::string what) {
  ArrayCursor c(file, t, n, std::move(what));
  c.enc_ = encoding;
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
  if (!encoding.has_header || !encoding.zlib) {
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
  // vtkZLibDataCompressor: [nblocks][block size][last block size][compressed size of each block].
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
    total_compressed += s;
  }
  const uint64_t total = c.nblocks_ == 0 ? 0 : (c.nblocks_ - 1) * c.block_ + (c.last_ ? c.last_ : c.block_);
  if (total != expected) mismatch(total);
  if (total_compressed > bytesLeft()) truncated(total_compressed);
  if (total > kMaxZlibRatio * total_compressed + 64 * c.nblocks_)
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
  if (ascii_) {
    FileLoc loc = fileLoc(file_->path());
    loc.line = lineOf(file_->view(), size_t((token_ ? token_ : p_) - file_->data()));
    throw InputError(loc, message);
  }
  const uint64_t i = next_ > 0 ? next_ - 1 : 0;
  if (exact_) failAtByte(data_offset_ + i * valueSize(type_), message);
  failAtByte(data_offset_, message + " (value " + std::to_string(i) + " of the decoded " + what_ + ")");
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
               what_ + ": invalid base64 character '" + std::string(1, *b64.badCharacter()) + "'");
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
  if (!enc_.zlib) {
    const size_t k = size_t(std::min<uint64_t>(kBase64Chunk, total_bytes_ - begin));
    buffer_.resize(k);
    readEncoded(k, buffer_.data());
    chunk_ = buffer_.data();
    chunk_begin_ = begin;
    chunk_size_ = k;
    dropConsumedPages();
    return true;
  }
  const uint64_t k = next_block_++;
  const uint64_t usize = (k + 1 == nblocks_ && last_) ? last_ : block_;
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
  uLongf len = uLongf(usize);
  const int rc = uncompress(buffer_.data(), &len, src, uLong(csize_[k]));
  if (rc != Z_OK || len != usize)
    failAtByte(size_t(at - file_->data()), what_ + ": zlib block " + std::to_string(k) + " of " +
                                               std::to_string(nblocks_) + " does not decompress to " +
                                               std::to_string(usize) + " bytes (" + zError(rc) + ")");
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
    if (!loadNextChunk()) fail(what_ + ": the data ends before value " + std::to_string(next_));
  if (b + size <= chunk_begin_ + chunk_size_) return chunk_ + (b - chunk_begin_);
  // A value across two chunks (zlib blocks need not be multiples of the value size).
  size_t have = size_t(chunk_begin_ + chunk_size_ - b);
  std::memcpy(straddle_, chunk_ + (b - chunk_begin_), have);
  while (have < size) {
    if (!loadNextChunk()) fail(what_ + ": the data ends before value " + std::to_string(next_));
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
      if (nextToken().empty())
        fail("unexpected end of " + what_ + ": expected " + std::to_string(n_) + " values, found " +
             std::to_string(next_));
      ++next_;
    }
    dropConsumedPages();
    return;
  }
  if (enc_.zlib) {
    // Whole blocks before the target byte are passed over without decompressing them.
    const uint64_t b = i * valueSize(type_);
    while (next_block_ < nblocks_) {
      const uint64_t start = next_block_ * block_;
      const uint64_t usize = (next_block_ + 1 == nblocks_ && last_) ? last_ : block_;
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
  ++next_;
  if (tok.empty())
    fail("unexpected end of " + what_ + ": expected " + std::to_string(n_) + " values, found " +
         std::to_string(next_ - 1));
  int64_t v = 0;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size())
    fail("expected an integer in " + what_ + ", found '" + printable(tok) + "'");
  return v;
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
  ++next_;
  if (tok.empty())
    fail("unexpected end of " + what_ + ": expected " + std::to_string(n_) + " values, found " +
         std::to_string(next_ - 1));
  double v = 0.0;
  const char* b = tok.data();
  const char* e = b + tok.size();
  const auto r = std::from_chars(b, e, v);
  if (r.ptr != e || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range))
    fail("expected a number in " + what_ + ", found '" + printable(tok) + "'");
  // Out-of-range values saturate to infinity, which the finiteness checks then report.
  if (r.ec == std::errc::result_out_of_range) v = (*b == '-' ? -1.0 : 1.0) * HUGE_VAL;
  if (type_ == ValueType::Float32) v = double(float(v));
  return v;
}

}  // namespace tessera::reader
