// A PNG whose image data arrives already compressed, in pieces made by many processes: the poster of
// a wall, compressed where its rows are (each display rank deflates the rows of its own tiles, in
// parallel with the others), so the master only joins bytes and writes them.
//
// How pieces join into one zlib stream: every piece is raw deflate data ending with a full flush
// (Z_FULL_FLUSH: byte-aligned, and the next piece refers to nothing before it), so pieces concatenate
// into a valid stream in row order; the zlib header, a final empty block and the Adler-32 of the whole
// (combined from the pieces' with adler32_combine) are written here. A PNG row is its filter byte and
// its pixels: `None` rows as they are, `Up` rows as the byte-wise difference to the row above (a
// rendered image's rows resemble each other, so the differences compress well).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tessera {

enum class PngFilter : uint8_t { None = 0, Up = 2 };

// Deflates pieces of filtered PNG rows (zlib level 1) as joinable segments.
class RowDeflater {
 public:
  RowDeflater();
  ~RowDeflater();
  RowDeflater(const RowDeflater&) = delete;
  RowDeflater& operator=(const RowDeflater&) = delete;

  // Appends the segment of `n` bytes to `out` and returns their Adler-32 (of the uncompressed bytes).
  uint32_t deflate(const uint8_t* data, size_t n, std::vector<uint8_t>& out);

 private:
  struct Stream;
  std::unique_ptr<Stream> stream_;
};

// The bytes of `row` as filter `filter` writes them (`above`: the row above, same columns; unused for
// None), into `out` (n bytes).
void filterRow(PngFilter filter, const uint8_t* row, const uint8_t* above, size_t n, uint8_t* out);

// Writes the PNG: the header at construction, the segments in stream order, the end at finish().
class PngStreamWriter {
 public:
  // Creates (truncates) `path`. Throws RuntimeError naming the path if it cannot.
  PngStreamWriter(const std::string& path, int width, int height);
  // Removes the file unless finish() succeeded (no truncated PNG that looks like a result).
  ~PngStreamWriter();
  PngStreamWriter(const PngStreamWriter&) = delete;
  PngStreamWriter& operator=(const PngStreamWriter&) = delete;

  // Appends a RowDeflater segment of `length` uncompressed bytes with Adler-32 `adler`.
  void append(const uint8_t* segment, size_t bytes, uint32_t adler, uint64_t length);
  // Ends the stream (final block, Adler-32 of everything) and the file. Throws RuntimeError naming the
  // path if the uncompressed length is not the image's (height x (1 + 3 width)) or writing fails.
  void finish();

 private:
  struct Png;
  void flushIdat();

  std::string path_;
  uint64_t expected_length_;
  uint64_t length_ = 0;
  uint32_t adler_ = 1;  // Adler-32 of nothing
  std::vector<uint8_t> idat_;
  std::unique_ptr<Png> png_;
};

}  // namespace tessera
