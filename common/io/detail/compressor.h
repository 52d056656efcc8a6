// The block compressors of VTK XML files: vtkZLibDataCompressor, vtkLZ4DataCompressor and
// vtkLZMADataCompressor, by their XML names, with one-block decompression and the largest ratio each
// can reach (so a corrupt header is refused before anything is allocated). Internal to the readers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tessera::reader {

enum class Compressor : uint8_t { None, ZLib, LZ4, LZMA };

// The compressor an XML file's compressor="..." attribute names ("" is None); nullopt if unknown.
std::optional<Compressor> compressorFromXml(std::string_view name);
// "vtkZLibDataCompressor", ... ("none" for None), and the list of accepted names for messages.
const char* compressorName(Compressor c);
const char* supportedCompressorsText();

// Upper bound of uncompressed / compressed bytes a real stream reaches (zlib: deflate's 1032:1; LZ4:
// 255:1 plus framing; LZMA: xz measured near 6900:1 on zeros, bounded at 16384:1).
uint64_t maxCompressionRatio(Compressor c);

// Decompresses one block of `compressed` bytes into exactly `size` bytes at dst. Returns an empty
// string on success, else what went wrong (the library's words), for the caller to locate.
std::string decompressBlock(Compressor c, const unsigned char* src, size_t compressed, unsigned char* dst,
                            size_t size);

}  // namespace tessera::reader
