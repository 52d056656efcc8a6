// Strip-by-strip PNG writing with libpng's row interface (png_write_row).
//
// libpng reports errors by calling a handler that must not return; we longjmp out of it, back into the
// function that called setjmp. A longjmp must never skip a C++ destructor, so each function below that
// calls setjmp holds only plain data (the Png struct, raw pointers, ints) and the C++ objects (the
// path, the exception) live in the member functions that call them. Every libpng call happens inside
// one of these functions, each with its own setjmp, because a jump buffer is only valid while the
// function that filled it is running.
#include "common/io/png_strip_writer.h"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <png.h>

#include "common/base/error.h"

namespace tessera {

namespace {
constexpr size_t kMessageSize = 256;
}  // namespace

struct PngStripWriter::Png {
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  char message[kMessageSize] = {0};  // libpng's error message, for the exception
};

namespace {

[[noreturn]] void onPngError(png_structp png, png_const_charp msg) {
  char* message = static_cast<char*>(png_get_error_ptr(png));
  std::snprintf(message, kMessageSize, "%s", msg ? msg : "unknown libpng error");
  std::longjmp(png_jmpbuf(png), 1);
}

void onPngWarning(png_structp, png_const_charp) {
  // Warnings from the writer concern ancillary chunks we do not write; nothing to show.
}

void setMessage(char* message, const char* text) {
  std::snprintf(message, kMessageSize, "%s", text);
}

// ---- the setjmp frames: plain data only

bool startPng(std::FILE* file, png_structp* png_out, png_infop* info_out, char* message, int width,
              int height) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, message, onPngError, onPngWarning);
  if (!png) {
    setMessage(message, "cannot create the libpng write structure");
    return false;
  }
  *png_out = png;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    setMessage(message, "cannot create the libpng info structure");
    return false;
  }
  *info_out = info;
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  // Posters are large and written by the master while the wall waits: zlib's fastest level with the
  // "up" filter (rows of a rendered image resemble the row above) is several times faster than the
  // defaults and the files are about as small.
  png_set_compression_level(png, 1);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  return true;
}

bool writePngRows(png_structp png, const uint8_t* rgb, int rows, size_t stride) {
  if (setjmp(png_jmpbuf(png))) return false;
  for (int y = 0; y < rows; ++y) png_write_row(png, rgb + size_t(y) * stride);
  return true;
}

bool endPng(png_structp png, png_infop info) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_write_end(png, info);
  return true;
}

}  // namespace

// ---- the class

PngStripWriter::PngStripWriter(const std::string& path, int width, int height)
    : path_(path), width_(width), height_(height), png_(std::make_unique<Png>()) {
  if (width <= 0 || height <= 0)
    throw RuntimeError(path + ": cannot write an empty image (" + std::to_string(width) + "x" +
                       std::to_string(height) + ")");
  // PNG limits each side to 2^31 - 1; an int cannot exceed that.
  png_->file = std::fopen(path.c_str(), "wb");
  if (!png_->file) throw RuntimeError(path + ": cannot open for writing: " + std::strerror(errno));
  if (!startPng(png_->file, &png_->png, &png_->info, png_->message, width, height)) {
    const std::string message = png_->message;
    broken_ = true;  // the destructor closes and removes the file
    throw RuntimeError(path + ": PNG write failed: " + message);
  }
}

PngStripWriter::PngStripWriter(PngStripWriter&&) noexcept = default;

PngStripWriter::~PngStripWriter() {
  if (!png_) return;  // moved from, or finished
  if (png_->png) png_destroy_write_struct(&png_->png, png_->info ? &png_->info : nullptr);
  if (png_->file) {
    std::fclose(png_->file);
    std::remove(path_.c_str());
  }
}

void PngStripWriter::fail(const std::string& what) {
  broken_ = true;
  throw RuntimeError(path_ + ": " + what);
}

void PngStripWriter::writeRows(const uint8_t* rgb, int rows) {
  if (!png_) throw RuntimeError(path_ + ": rows written after the PNG was finished");
  if (broken_) throw RuntimeError(path_ + ": cannot write rows after an earlier PNG write error");
  if (rows < 0 || rows > height_ - rows_written_)
    throw RuntimeError(path_ + ": cannot write " + std::to_string(rows) + " rows at row " +
                       std::to_string(rows_written_) + ": the image has only " + std::to_string(height_) +
                       " rows");
  if (rows == 0) return;
  TESSERA_CHECK(rgb != nullptr);
  if (!writePngRows(png_->png, rgb, rows, size_t(width_) * 3))
    fail(std::string("PNG write failed at row ") + std::to_string(rows_written_) + ": " + png_->message);
  rows_written_ += rows;
}

void PngStripWriter::finish() {
  if (!png_) throw RuntimeError(path_ + ": the PNG was already finished");
  if (broken_) throw RuntimeError(path_ + ": cannot finish the PNG after an earlier write error");
  if (rows_written_ != height_)
    throw RuntimeError(path_ + ": PNG incomplete: " + std::to_string(rows_written_) + " of " +
                       std::to_string(height_) + " rows were written");
  if (!endPng(png_->png, png_->info)) fail(std::string("PNG write failed at the end: ") + png_->message);
  png_destroy_write_struct(&png_->png, &png_->info);
  std::FILE* file = png_->file;
  png_->file = nullptr;
  // fclose flushes the last buffered bytes; a full disk shows up here.
  if (std::fclose(file) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(path_.c_str());
    png_.reset();
    throw RuntimeError(path_ + ": write failed: " + reason);
  }
  png_.reset();
}

}  // namespace tessera
