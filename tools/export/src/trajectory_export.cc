#include "monotag/export/trajectory_export.h"

#include <cmath>
#include <cstdio>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag {
namespace {

std::string Line(const char* format, const double* values, int count) {
  std::string line;
  char number[64];
  for (int i = 0; i < count; ++i) {
    std::snprintf(number, sizeof(number), format, values[i]);
    line += (i ? " " : "") + std::string(number);
  }
  return line + "\n";
}

}  // namespace

int WriteTrajectoryExport(const RunRecords& run, const std::string& format, const std::string& folder) {
  if (format != "tum" && format != "euroc" && format != "kitti")
    throw ConfigError("unknown trajectory format '" + format + "' (tum, euroc, kitti)");
  int written = 0;
  for (const std::string& map : run.map_ids) {
    std::string poses, times;
    if (format == "euroc") poses = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
    if (format == "tum") poses = "# timestamp_s tx ty tz qx qy qz qw (world_from_camera, " + map + ")\n";
    for (const FrameView& f : run.frames) {
      if (f.map_id != map || !f.world_from_camera) continue;
      const Rigid3d& p = *f.world_from_camera;
      const Eigen::Quaterniond& q = p.rotation;
      char head[64];
      if (format == "tum") {
        std::snprintf(head, sizeof(head), "%.9f ", f.timestamp_s);
        const double v[] = {p.translation.x(), p.translation.y(), p.translation.z(), q.x(), q.y(), q.z(), q.w()};
        poses += head + Line("%.9g", v, 7);
      } else if (format == "euroc") {
        std::snprintf(head, sizeof(head), "%lld,", static_cast<long long>(std::llround(f.timestamp_s * 1e9)));
        char row[512];
        std::snprintf(row, sizeof(row), "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", p.translation.x(), p.translation.y(),
                      p.translation.z(), q.w(), q.x(), q.y(), q.z());
        poses += head + std::string(row);
      } else {
        const Eigen::Matrix<double, 3, 4> m = p.ToMatrix3x4();
        double v[12];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 4; ++c) v[4 * r + c] = m(r, c);
        poses += Line("%.9g", v, 12);
        std::snprintf(head, sizeof(head), "%lld %.9f\n", static_cast<long long>(f.frame), f.timestamp_s);
        times += head;
      }
      ++written;
    }
    const std::string base = folder + "/" + map;
    WriteFileAtomically(base + (format == "tum" ? ".tum" : format == "euroc" ? ".csv" : ".txt"), poses);
    if (format == "kitti") WriteFileAtomically(base + ".times.txt", times);
  }
  return written;
}

}  // namespace monotag
