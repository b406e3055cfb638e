#include "monotag/core/trajectory.h"

#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/core/file_io.h"

namespace monotag {
namespace {

std::string LineContext(const std::string& path, int line_number) {
  return "'" + path + "' line " + std::to_string(line_number);
}

}  // namespace

Trajectory ReadTumTrajectory(const std::string& path) {
  Trajectory trajectory;
  ForEachDataLine(path, [&](const std::string& line, int line_number) {
    std::istringstream fields(line);
    std::string stamp;
    double tx, ty, tz, qx, qy, qz, qw;
    if (!(fields >> stamp >> tx >> ty >> tz >> qx >> qy >> qz >> qw))
      throw IoError(LineContext(path, line_number) + ": expected 8 TUM fields");
    StampedPose pose;
    if (!ParseDecimalSecondsToNs(stamp, &pose.timestamp_ns))
      throw IoError(LineContext(path, line_number) + ": bad timestamp '" + stamp + "' (expected seconds, at most " +
                    std::to_string(kMaxTimestampSeconds) + ")");
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw IoError(LineContext(path, line_number) + ": quaternion is not unit-norm");
    pose.world_from_body = Rigid3d(q, Eigen::Vector3d(tx, ty, tz));
    trajectory.push_back(pose);
  });
  return trajectory;
}

Trajectory ReadEurocTrajectory(const std::string& path) {
  Trajectory trajectory;
  ForEachDataLine(path, [&](std::string line, int line_number) {
    for (char& c : line)
      if (c == ',') c = ' ';
    std::istringstream fields(line);
    long long t_ns;
    double px, py, pz, qw, qx, qy, qz;
    if (!(fields >> t_ns >> px >> py >> pz >> qw >> qx >> qy >> qz))
      throw IoError(LineContext(path, line_number) + ": expected EuRoC fields t,p,q");
    trajectory.push_back(
        {t_ns, Rigid3d(Eigen::Quaterniond(qw, qx, qy, qz), Eigen::Vector3d(px, py, pz))});
  });
  return trajectory;
}

Trajectory ReadTrajectory(const std::string& path) {
  const std::string content = ReadTextFile(path);
  std::istringstream in(content);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    return line.find(',') != std::string::npos ? ReadEurocTrajectory(path)
                                               : ReadTumTrajectory(path);
  }
  return {};
}

std::string FormatTumTrajectory(const Trajectory& trajectory) {
  std::string out;
  char buffer[256];
  for (const StampedPose& pose : trajectory) {
    Eigen::Quaterniond q = pose.world_from_body.rotation.normalized();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d& t = pose.world_from_body.translation;
    const long long seconds = pose.timestamp_ns / kNanosecondsPerSecond;
    const long long fraction = pose.timestamp_ns % kNanosecondsPerSecond;
    std::snprintf(buffer, sizeof(buffer), "%lld.%09lld %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                  seconds, fraction, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
    out += buffer;
  }
  return out;
}

void WriteTumTrajectory(const std::string& path, const Trajectory& trajectory) {
  WriteFileAtomically(path, FormatTumTrajectory(trajectory));
}

}  // namespace monotag
