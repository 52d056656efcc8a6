#include "display/stats_csv.h"

#include <cmath>
#include <cstdio>

#include "common/base/error.h"

namespace tessera {

namespace {
// Seconds of the real-time clock with microseconds (the frame-lock skew is measured in milliseconds).
std::string presentedAt(const FrameStats& s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6f", s.presented_at);
  return text;
}
}  // namespace

StatsCsv::StatsCsv(const std::string& path) : path_(path), out_(path) {
  if (!out_) throw RuntimeError("cannot write the statistics file " + path);
  out_
      << "frame,rank,role,load_s,generate_s,project_s,encode_s,send_s,composite_s,resolve_s,present_s,"
         "particles,active_subpixels,bytes_sent,bytes_received,peak_rss_mb,presented_at,error_estimate,cells,"
         "cells_culled,cells_empty,partitions_culled,cells_clamped,level_unclamped\n";
}

void StatsCsv::write(std::span<const FrameStats> frame) {
  for (const FrameStats& s : frame) {
    const StageSeconds& t = s.seconds;
    out_ << s.frame_id << ',' << s.rank << ',' << rankRoleName(s.role) << ',' << t.load << ',' << t.generate
         << ',' << t.project << ',' << t.encode << ',' << t.send << ',' << t.composite << ',' << t.resolve
         << ',' << t.present << ',' << s.particles << ',' << s.active_subpixels << ',' << s.bytes_sent << ','
         << s.bytes_received << ',' << double(s.peak_rss_bytes) / (1 << 20) << ',' << presentedAt(s) << ',';
    // The rank's tiles' reference-free RMSE estimate (the master's row: the whole frame's); empty
    // without noise tracking or with fewer than two repetitions.
    if (s.noise_samples) out_ << std::sqrt(s.noise_sum_squared / double(s.noise_samples));
    out_ << ',' << s.cells << ',' << s.cells_culled << ',' << s.cells_empty << ',' << s.partitions_culled
         << ',' << s.cells_clamped << ',' << s.level_unclamped << '\n';
  }
  if (!out_.flush()) throw RuntimeError("cannot write the statistics file " + path_);
}

}  // namespace tessera
