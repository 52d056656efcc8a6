// Writes an 8-bit RGB PNG a horizontal strip at a time, so a poster far larger than memory (16384 x
// 16384 is 768 MB of RGB) needs only the strip being assembled plus libpng's few row buffers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace tessera {

class PngStripWriter {
 public:
  // Creates (truncates) `path` and writes the PNG header. Throws RuntimeError naming the path when the
  // file cannot be created or the size is not positive.
  PngStripWriter(const std::string& path, int width, int height);
  PngStripWriter(const PngStripWriter&) = delete;
  PngStripWriter& operator=(const PngStripWriter&) = delete;
  PngStripWriter(PngStripWriter&&) noexcept;
  PngStripWriter& operator=(PngStripWriter&&) = delete;
  // Closes without throwing; removes the file unless finish() succeeded, so no truncated PNG that
  // looks like a result is left behind.
  ~PngStripWriter();

  // Appends `rows` rows (rows * width * 3 bytes, top row first) below those already written. Throws
  // RuntimeError naming the path if that would pass the image height (nothing is written then) or if
  // libpng or the file fails (the writer is unusable afterwards).
  void writeRows(const uint8_t* rgb, int rows);
  // Writes the end of the PNG and closes the file. Throws RuntimeError naming the path if not every
  // row was written (the file stays incomplete and the destructor removes it) or if closing fails.
  void finish();

  int width() const { return width_; }
  int height() const { return height_; }
  int rowsWritten() const { return rows_written_; }

 private:
  struct Png;  // libpng state and the open FILE, plain data only (see the .cpp about setjmp)
  void fail(const std::string& what);

  std::string path_;
  int width_ = 0, height_ = 0;
  int rows_written_ = 0;
  bool broken_ = false;  // libpng failed earlier: its structures must not be used again
  std::unique_ptr<Png> png_;
};

}  // namespace tessera
