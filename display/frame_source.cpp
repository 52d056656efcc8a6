#include "display/frame_source.h"

#include <cctype>
#include <cstdio>

#include "common/base/error.h"

namespace tessera {

namespace {

// The conversion's [begin, end) in `pattern`, or npos; throws for anything but one %[0][width]d.
std::pair<size_t, size_t> findConversion(const std::string& pattern, const std::string& option) {
  size_t begin = std::string::npos, end = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) && j - i <= 2) ++j;
    if (j >= pattern.size() || pattern[j] != 'd' || begin != std::string::npos)
      throw InputError("option '--" + option +
                       "' takes one frame number such as %04d (and %% for a %), found '" + pattern + "'");
    begin = i;
    end = j + 1;
    i = j;
  }
  return {begin, end};
}

}  // namespace

bool hasFrameNumber(const std::string& pattern, const std::string& option) {
  return findConversion(pattern, option).first != std::string::npos;
}

std::string framePath(const std::string& pattern, uint64_t frame) {
  const auto [begin, end] = findConversion(pattern, "frame path");
  std::string out;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (i == begin) {
      const std::string spec = pattern.substr(begin, end - begin - 1) + "llu";
      char number[32];
      std::snprintf(number, sizeof number, spec.c_str(), static_cast<unsigned long long>(frame));
      out += number;
      i = end - 1;
    } else if (pattern[i] == '%' && i + 1 < pattern.size() && pattern[i + 1] == '%') {
      out += '%';
      ++i;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

double orbitAzimuth(double base_deg, int frame, int frames, double degrees) {
  return base_deg + double(frame) * degrees / double(frames);
}

OrbitFrames::OrbitFrames(const Framing& base, int frames, double degrees, std::string poster_pattern,
                         std::string tiles_pattern)
    : base_(base),
      frames_(frames),
      degrees_(degrees),
      poster_pattern_(std::move(poster_pattern)),
      tiles_pattern_(std::move(tiles_pattern)) {
  TESSERA_CHECK(frames >= 1);
}

std::optional<FrameRequest> OrbitFrames::next(uint64_t frame_id) {
  if (frame_id >= uint64_t(frames_)) return std::nullopt;
  next_ = frame_id + 1;
  FrameRequest r;
  r.framing = base_;
  r.framing.azimuth_deg = orbitAzimuth(base_.azimuth_deg, int(frame_id), frames_, degrees_);
  r.poster_path = poster_pattern_.empty() ? "" : framePath(poster_pattern_, frame_id);
  r.tiles_dir = tiles_pattern_.empty() ? "" : framePath(tiles_pattern_, frame_id);
  return r;
}

}  // namespace tessera
