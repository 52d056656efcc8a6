#include "common/io/detail/compressor.h"

#include <libdeflate.h>
#include <lz4.h>
#include <lzma.h>

#include <climits>
#include <memory>
#include <new>

namespace tessera::reader {

std::optional<Compressor> compressorFromXml(std::string_view name) {
  if (name.empty()) return Compressor::None;
  if (name == "vtkZLibDataCompressor") return Compressor::ZLib;
  if (name == "vtkLZ4DataCompressor") return Compressor::LZ4;
  if (name == "vtkLZMADataCompressor") return Compressor::LZMA;
  return std::nullopt;
}

const char* compressorName(Compressor c) {
  switch (c) {
    case Compressor::None:
      return "none";
    case Compressor::ZLib:
      return "vtkZLibDataCompressor";
    case Compressor::LZ4:
      return "vtkLZ4DataCompressor";
    case Compressor::LZMA:
      return "vtkLZMADataCompressor";
  }
  return "?";
}

const char* supportedCompressorsText() {
  return "vtkZLibDataCompressor, vtkLZ4DataCompressor, vtkLZMADataCompressor (or no compressor)";
}

uint64_t maxCompressionRatio(Compressor c) {
  switch (c) {
    case Compressor::None:
      return 1;
    case Compressor::ZLib:
      return 1032;
    case Compressor::LZ4:
      return 256;
    case Compressor::LZMA:
      return 16384;
  }
  return 1;
}

std::string decompressBlock(Compressor c, const unsigned char* src, size_t compressed, unsigned char* dst,
                            size_t size) {
  switch (c) {
    case Compressor::None:
      return "not a compressed array";
    case Compressor::ZLib: {
      // libdeflate, not zlib's inflate: whole blocks into a buffer of their known size are its case, at
      // 2.1-2.35x zlib's speed on the airflow set's 32 KiB blocks (docs/BENCHMARKS.md); the zlib header
      // and the Adler-32 are checked the same. One decompressor per thread, made on first use.
      struct Free {
        void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
      };
      thread_local const std::unique_ptr<libdeflate_decompressor, Free> d(libdeflate_alloc_decompressor());
      if (!d) throw std::bad_alloc();
      size_t len = 0;
      switch (libdeflate_zlib_decompress(d.get(), src, compressed, dst, size, &len)) {
        case LIBDEFLATE_SUCCESS:
          return len == size ? std::string() : "it holds " + std::to_string(len) + " bytes";
        case LIBDEFLATE_INSUFFICIENT_SPACE:
          return "it holds more than " + std::to_string(size) + " bytes";
        default:
          return "data error";  // a bad zlib header, deflate stream or Adler-32
      }
    }
    case Compressor::LZ4: {
      if (compressed > size_t(INT_MAX) || size > size_t(INT_MAX)) return "a block larger than 2 GiB";
      // The whole output must be produced: a shorter result means a corrupt or truncated block.
      const int n = LZ4_decompress_safe(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(dst),
                                        int(compressed), int(size));
      if (n < 0) return "corrupt LZ4 data";
      if (size_t(n) != size) return "it holds " + std::to_string(n) + " bytes";
      return {};
    }
    case Compressor::LZMA: {
      // VTK writes each block as a complete .xz stream (lzma_easy_buffer_encode).
      uint64_t memlimit = UINT64_MAX;
      size_t in_pos = 0, out_pos = 0;
      const lzma_ret rc =
          lzma_stream_buffer_decode(&memlimit, 0, nullptr, src, &in_pos, compressed, dst, &out_pos, size);
      if (rc == LZMA_OK && out_pos == size) return {};
      switch (rc) {
        case LZMA_OK:
          return "it holds " + std::to_string(out_pos) + " bytes";
        case LZMA_FORMAT_ERROR:
          return "not an .xz stream";
        case LZMA_DATA_ERROR:
          return "corrupt LZMA data";
        case LZMA_BUF_ERROR:
          return "the stream is truncated or holds more bytes";
        case LZMA_OPTIONS_ERROR:
          return "unsupported .xz options";
        case LZMA_UNSUPPORTED_CHECK:
          return "unsupported .xz integrity check";
        case LZMA_MEM_ERROR:
          return "out of memory";
        default:
          return "LZMA error " + std::to_string(int(rc));
      }
    }
  }
  return "unknown compressor";
}

}  // namespace tessera::reader
