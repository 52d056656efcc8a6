#include "display/stats_csv.h"

#include "common/base/error.h"

namespace tessera {

StatsCsv::StatsCsv(const std::string& path) : path_(path), out_(path) {
  if (!out_) throw RuntimeError("cannot write the statistics file " + path);
  out_ << "frame,rank,role,load_s,generate_s,project_s,encode_s,send_s,composite_s,resolve_s,present_s,"
          "particles,active_subpixels,bytes_sent,bytes_received,peak_rss_mb\n";
}

void StatsCsv::write(std::span<const FrameStats> frame) {
  for (const FrameStats& s : frame) {
    const StageSeconds& t = s.seconds;
    out_ << s.frame_id << ',' << s.rank << ',' << rankRoleName(s.role) << ',' << t.load << ',' << t.generate
         << ',' << t.project << ',' << t.encode << ',' << t.send << ',' << t.composite << ',' << t.resolve
         << ',' << t.present << ',' << s.particles << ',' << s.active_subpixels << ',' << s.bytes_sent << ','
         << s.bytes_received << ',' << double(s.peak_rss_bytes) / (1 << 20) << '\n';
  }
  if (!out_.flush()) throw RuntimeError("cannot write the statistics file " + path_);
}

}  // namespace tessera
