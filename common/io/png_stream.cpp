// Pre-compressed PNG image data (png_stream.h). libpng writes the signature, IHDR, the IDAT chunks
// (png_write_chunk: the bytes as they are, with their CRC) and IEND; zlib deflates and combines the
// Adler-32s. libpng reports errors by longjmp, so its calls sit in small functions holding no C++ objects.
#include "common/io/png_stream.h"

#include <png.h>
#include <zlib.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "common/base/error.h"

namespace tessera {

// ---- RowDeflater

struct RowDeflater::Stream {
  z_stream z{};
};

RowDeflater::RowDeflater() : stream_(std::make_unique<Stream>()) {
  // Raw deflate (no zlib header: the writer has one for the whole image), level 1: posters are large
  // and written while the wall waits.
  if (deflateInit2(&stream_->z, 1, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw RuntimeError("cannot start zlib's deflate for the poster");
}

RowDeflater::~RowDeflater() {
  deflateEnd(&stream_->z);
}

uint32_t RowDeflater::deflate(const uint8_t* data, size_t n, std::vector<uint8_t>& out) {
  z_stream& z = stream_->z;
  // A fresh stream per segment: it refers to nothing before it, so segments join in any company.
  deflateReset(&z);
  z.next_in = const_cast<Bytef*>(data);
  z.avail_in = uInt(n);
  size_t used = out.size();
  do {
    out.resize(used + deflateBound(&z, uLong(z.avail_in)) + 16);
    z.next_out = out.data() + used;
    z.avail_out = uInt(out.size() - used);
    // A sync flush ends on a byte boundary with a non-final block: the next segment may follow.
    const int status = ::deflate(&z, Z_SYNC_FLUSH);
    if (status != Z_OK && status != Z_BUF_ERROR) throw RuntimeError("zlib's deflate failed on the poster");
    used = out.size() - z.avail_out;
  } while (z.avail_out == 0 || z.avail_in > 0);
  out.resize(used);
  return uint32_t(adler32(1, data, uInt(n)));
}

void filterRow(PngFilter filter, const uint8_t* row, const uint8_t* above, size_t n, uint8_t* out) {
  if (filter == PngFilter::None) {
    std::memcpy(out, row, n);
    return;
  }
  for (size_t i = 0; i < n; ++i) out[i] = uint8_t(row[i] - above[i]);
}

// ---- PngStreamWriter

struct PngStreamWriter::Png {
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  char message[256] = "";
};

namespace {

constexpr size_t kIdatBytes = 1 << 20;

void onError(png_structp png, png_const_charp message) {
  auto* state = static_cast<char*>(png_get_error_ptr(png));
  std::snprintf(state, 256, "%s", message);
  std::longjmp(png_jmpbuf(png), 1);
}

bool startPng(std::FILE* file, png_structp* png_out, png_infop* info_out, char* message, int width,
              int height) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, message, onError, nullptr);
  if (!png) return std::snprintf(message, 256, "cannot create the libpng write structure"), false;
  *png_out = png;
  png_infop info = png_create_info_struct(png);
  if (!info) return std::snprintf(message, 256, "cannot create the libpng info structure"), false;
  *info_out = info;
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  return true;
}

bool writeChunk(png_structp png, const char* name, const uint8_t* data, size_t n) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_write_chunk(png, reinterpret_cast<png_const_bytep>(name), data, n);
  return true;
}

}  // namespace

PngStreamWriter::PngStreamWriter(const std::string& path, int width, int height)
    : path_(path),
      expected_length_(uint64_t(height) * (1 + 3 * uint64_t(width))),
      png_(std::make_unique<Png>()) {
  if (width <= 0 || height <= 0)
    throw RuntimeError(path + ": cannot write an empty image (" + std::to_string(width) + "x" +
                       std::to_string(height) + ")");
  png_->file = std::fopen(path.c_str(), "wb");
  if (!png_->file) throw RuntimeError(path + ": cannot open for writing: " + std::strerror(errno));
  if (!startPng(png_->file, &png_->png, &png_->info, png_->message, width, height))
    throw RuntimeError(path + ": PNG write failed: " + png_->message);
  // The zlib header of the image's one stream: deflate, 32 KiB window, fastest level (0x78 0x01).
  idat_ = {0x78, 0x01};
}

PngStreamWriter::~PngStreamWriter() {
  if (!png_) return;
  if (png_->png) png_destroy_write_struct(&png_->png, png_->info ? &png_->info : nullptr);
  if (png_->file) {
    std::fclose(png_->file);
    std::remove(path_.c_str());
  }
}

void PngStreamWriter::flushIdat() {
  if (idat_.empty()) return;
  if (!writeChunk(png_->png, "IDAT", idat_.data(), idat_.size()))
    throw RuntimeError(path_ + ": PNG write failed: " + png_->message);
  idat_.clear();
}

void PngStreamWriter::append(const uint8_t* segment, size_t bytes, uint32_t adler, uint64_t length) {
  TESSERA_CHECK(png_ && png_->file);
  adler_ = uint32_t(adler32_combine(adler_, adler, z_off_t(length)));
  length_ += length;
  idat_.insert(idat_.end(), segment, segment + bytes);
  if (idat_.size() >= kIdatBytes) flushIdat();
}

void PngStreamWriter::finish() {
  TESSERA_CHECK(png_ && png_->file);
  if (length_ != expected_length_)
    throw RuntimeError(path_ + ": PNG incomplete: " + std::to_string(length_) + " of " +
                       std::to_string(expected_length_) + " bytes of image data");
  // A final empty block with fixed codes (BFINAL 1, BTYPE 01, end of block), then the Adler-32.
  const uint8_t end[] = {
      0x03, 0x00, uint8_t(adler_ >> 24), uint8_t(adler_ >> 16), uint8_t(adler_ >> 8), uint8_t(adler_)};
  idat_.insert(idat_.end(), std::begin(end), std::end(end));
  flushIdat();
  if (!writeChunk(png_->png, "IEND", nullptr, 0))
    throw RuntimeError(path_ + ": PNG write failed: " + png_->message);
  png_destroy_write_struct(&png_->png, &png_->info);
  std::FILE* file = png_->file;
  png_->file = nullptr;
  if (std::fclose(file) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(path_.c_str());
    png_.reset();
    throw RuntimeError(path_ + ": write failed: " + reason);
  }
  png_.reset();
}

}  // namespace tessera
