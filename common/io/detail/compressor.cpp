#include "common/io/detail/compressor.h"

#include <lz4.h>
#include <lzma.h>
#include <zlib.h>

#include <climits>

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
      uLongf len = uLongf(size);
      const int rc = uncompress(dst, &len, src, uLong(compressed));
      if (rc != Z_OK) return zError(rc);
      if (len != size) return "it holds " + std::to_string(len) + " bytes";
      return {};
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
