// PNG input/output with libpng, and image comparison.
//
// libpng reports errors through a callback that must not return; we longjmp out of it. A longjmp
// must never skip a C++ destructor, so every function that calls setjmp below holds only plain data
// (raw pointers, fixed char buffers) and C++ objects live in its caller. The caller turns the stored
// message into an exception after the libpng structures have been destroyed.
#include "common/model/image.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <system_error>

#include <png.h>

#include "common/base/error.h"

namespace tessera {
namespace {

// Where the error callback leaves libpng's message.
struct PngErrorSink {
  char message[256] = {0};
};

[[noreturn]] void pngError(png_structp png, png_const_charp msg) {
  auto* sink = static_cast<PngErrorSink*>(png_get_error_ptr(png));
  std::snprintf(sink->message, sizeof(sink->message), "%s", msg ? msg : "unknown libpng error");
  std::longjmp(png_jmpbuf(png), 1);
}

void pngWarning(png_structp, png_const_charp) {
  // Warnings (e.g. an unknown ancillary chunk, a bad gamma value) do not affect the 8-bit pixels we
  // read or write, so they are not shown.
}

// Owns the FILE* so that every exit path closes it.
struct File {
  std::FILE* f = nullptr;
  ~File() {
    if (f) std::fclose(f);
  }
};

// ---- writing

struct PngWriteJob {
  std::FILE* file;
  int width, height;
  const uint8_t* rgb;  // 3 bytes per pixel, top row first
  PngErrorSink errors;
};

// Returns false with job->errors.message set when libpng fails. Only plain data in this frame.
bool writePngRaw(PngWriteJob* job) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &job->errors, pngError, pngWarning);
  if (!png) {
    std::snprintf(job->errors.message, sizeof(job->errors.message), "cannot create libpng write structure");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    if (!info) std::snprintf(job->errors.message, sizeof(job->errors.message), "cannot create libpng info");
    png_destroy_write_struct(&png, info ? &info : nullptr);
    return false;
  }
  png_init_io(png, job->file);
  // The poster writer's settings (io/png_strip_writer.cpp), so a poster and the same image written
  // here are the same file, byte for byte.
  png_set_compression_level(png, 1);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_set_IHDR(png, info, static_cast<png_uint_32>(job->width), static_cast<png_uint_32>(job->height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const size_t stride = size_t(job->width) * 3;
  for (int y = 0; y < job->height; ++y) png_write_row(png, job->rgb + size_t(y) * stride);
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

// ---- reading

struct PngReadJob {
  std::FILE* file;
  PngErrorSink errors;
  png_structp png = nullptr;
  png_infop info = nullptr;
  png_uint_32 width = 0, height = 0;
  size_t rowbytes = 0;
};

// Reads the header and sets up conversion of every colour type and depth to 8-bit RGB.
bool readPngHeader(PngReadJob* job) {
  job->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &job->errors, pngError, pngWarning);
  if (!job->png) {
    std::snprintf(job->errors.message, sizeof(job->errors.message), "cannot create libpng read structure");
    return false;
  }
  job->info = png_create_info_struct(job->png);
  if (!job->info) {
    std::snprintf(job->errors.message, sizeof(job->errors.message), "cannot create libpng info");
    return false;
  }
  if (setjmp(png_jmpbuf(job->png))) return false;
  png_init_io(job->png, job->file);
  png_set_sig_bytes(job->png, 8);  // the caller has checked the signature
  png_read_info(job->png, job->info);
  const int color_type = png_get_color_type(job->png, job->info);
  const int depth = png_get_bit_depth(job->png, job->info);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(job->png);
  if (color_type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(job->png);
  if (depth == 16) png_set_strip_16(job->png);
  // Alpha (including a tRNS transparency key) is dropped, not composited: our images are opaque
  // renderings, and a comparison should see the stored colour.
  // png_set_palette_to_rgb turns a tRNS chunk into an alpha channel, hence the second condition.
  if ((color_type & PNG_COLOR_MASK_ALPHA) || png_get_valid(job->png, job->info, PNG_INFO_tRNS))
    png_set_strip_alpha(job->png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA)
    png_set_gray_to_rgb(job->png);
  png_set_interlace_handling(job->png);
  png_read_update_info(job->png, job->info);
  job->width = png_get_image_width(job->png, job->info);
  job->height = png_get_image_height(job->png, job->info);
  job->rowbytes = png_get_rowbytes(job->png, job->info);
  return true;
}

// Reads all rows (row pointers provided by the caller) and the trailing chunks, so that a file cut
// short anywhere is an error.
bool readPngRows(PngReadJob* job, png_bytepp rows) {
  if (setjmp(png_jmpbuf(job->png))) return false;
  png_read_image(job->png, rows);
  png_read_end(job->png, nullptr);
  return true;
}

// Destroys the read structures whatever happens in readPng.
struct PngReadGuard {
  PngReadJob* job;
  ~PngReadGuard() {
    if (job->png) png_destroy_read_struct(&job->png, job->info ? &job->info : nullptr, nullptr);
  }
};

void checkSameSize(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw InputError("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                     " and " + std::to_string(b.width) + "x" + std::to_string(b.height));
}

}  // namespace

void writePng(const std::string& path, const Image& image) {
  TESSERA_CHECK_EQ(image.rgb.size(), size_t(image.width) * size_t(image.height) * 3);
  if (image.width <= 0 || image.height <= 0)
    throw RuntimeError(path + ": cannot write an empty image (" + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + ")");
  File file;
  file.f = std::fopen(path.c_str(), "wb");
  if (!file.f) throw RuntimeError(path + ": cannot open for writing: " + std::strerror(errno));
  PngWriteJob job{file.f, image.width, image.height, image.rgb.data(), {}};
  if (!writePngRaw(&job)) throw RuntimeError(path + ": PNG write failed: " + job.errors.message);
  std::FILE* f = file.f;
  file.f = nullptr;
  // fclose flushes; a full disk shows up here, not in fwrite.
  if (std::fclose(f) != 0) throw RuntimeError(path + ": write failed: " + std::strerror(errno));
}

Image readPng(const std::string& path) {
  FileLoc loc;
  loc.file = path;
  File file;
  file.f = std::fopen(path.c_str(), "rb");
  if (!file.f) throw InputError(loc, std::string("cannot open for reading: ") + std::strerror(errno));
  png_byte signature[8] = {0};
  const size_t got = std::fread(signature, 1, sizeof(signature), file.f);
  if (got != sizeof(signature) || png_sig_cmp(signature, 0, sizeof(signature)) != 0)
    throw InputError(loc, got == 0 ? "not a PNG file: the file is empty" : "not a PNG file: bad signature");

  PngReadJob job;
  job.file = file.f;
  PngReadGuard guard{&job};
  if (!readPngHeader(&job))
    throw InputError(loc, std::string("invalid or truncated PNG: ") + job.errors.message);
  if (job.width == 0 || job.height == 0 || job.width > uint32_t(std::numeric_limits<int>::max()) ||
      job.height > uint32_t(std::numeric_limits<int>::max()))
    throw InputError(loc,
                     "unsupported PNG size " + std::to_string(job.width) + "x" + std::to_string(job.height));
  TESSERA_CHECK_EQ(job.rowbytes, size_t(job.width) * 3);
  // The header's size is allocated before any pixel is decoded, so a lying header in a small file must
  // not ask for gigabytes: deflate expands at most 1032:1, and a 1-bit pixel becomes 24 bits of RGB.
  std::error_code size_error;
  const uint64_t file_bytes = std::filesystem::file_size(path, size_error);
  const uint64_t rgb_bytes = uint64_t(job.width) * uint64_t(job.height) * 3;
  if (!size_error && rgb_bytes > 24 * 1032 * file_bytes + (uint64_t(1) << 20))
    throw InputError(loc, "invalid PNG: the header's " + std::to_string(job.width) + "x" +
                              std::to_string(job.height) + " pixels cannot be stored in a file of " +
                              std::to_string(file_bytes) + " bytes");

  Image image(static_cast<int>(job.width), static_cast<int>(job.height));
  std::vector<png_bytep> rows(job.height);
  for (png_uint_32 y = 0; y < job.height; ++y) rows[y] = image.pixel(0, static_cast<int>(y));
  if (!readPngRows(&job, rows.data()))
    throw InputError(loc, std::string("invalid or truncated PNG: ") + job.errors.message);
  return image;
}

ImageDifference compareImages(const Image& a, const Image& b) {
  checkSameSize(a, b);
  ImageDifference d;
  const size_t n = a.rgb.size();
  if (n == 0) {
    d.psnr = std::numeric_limits<double>::infinity();
    return d;
  }
  // Integer sums are exact (at most 255^2 per channel; uint64 overflows only past 2.8e14 channels).
  uint64_t sum_sq = 0, sum_abs = 0;
  int max_abs = 0;
  for (size_t i = 0; i < n; ++i) {
    const int diff = std::abs(int(a.rgb[i]) - int(b.rgb[i]));
    sum_sq += uint64_t(diff) * uint64_t(diff);
    sum_abs += uint64_t(diff);
    max_abs = std::max(max_abs, diff);
  }
  d.rmse = std::sqrt(double(sum_sq) / double(n));
  d.mean_abs = double(sum_abs) / double(n);
  d.max_abs = max_abs;
  d.psnr = sum_sq == 0 ? std::numeric_limits<double>::infinity() : 20.0 * std::log10(255.0 / d.rmse);
  return d;
}

Image differenceImage(const Image& a, const Image& b, double gain) {
  checkSameSize(a, b);
  Image out(a.width, a.height);
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const double diff = std::abs(double(a.rgb[i]) - double(b.rgb[i])) * gain;
    out.rgb[i] = static_cast<uint8_t>(std::clamp(std::lround(diff), 0L, 255L));
  }
  return out;
}

}  // namespace tessera
