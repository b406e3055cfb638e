#include "monotag/core/trajectory.h"

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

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
    if (!(std::abs(q.norm() - 1.0) <= 1e-3))  // also refuses NaN
      throw IoError(LineContext(path, line_number) + ": quaternion is not unit-norm");
    if (!std::isfinite(tx) || !std::isfinite(ty) || !std::isfinite(tz))
      throw IoError(LineContext(path, line_number) + ": position is not finite");
    pose.world_from_body = Rigid3d(q, Eigen::Vector3d(tx, ty, tz));
    trajectory.push_back(pose);
  });
  return trajectory;
}

Trajectory ReadEurocTrajectory(const std::string& path) {
  Trajectory trajectory;
  ForEachDataLine(path, [&](const std::string& line, int line_number) {
    std::vector<std::string> fields;
    std::istringstream in(line);
    for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
    // EuRoC ground truth: t[ns], p xyz, q wxyz, then optional velocity and biases.
    if (fields.size() < 8)
      throw IoError(LineContext(path, line_number) + ": expected EuRoC fields t[ns],px,py,pz,qw,qx,qy,qz, got " +
                    std::to_string(fields.size()) + " fields");
    const auto number = [&](size_t i) {
      char* end = nullptr;
      const double value = std::strtod(fields[i].c_str(), &end);
      if (end == fields[i].c_str() || std::string(end).find_first_not_of(" \t\r") != std::string::npos ||
          !std::isfinite(value))
        throw IoError(LineContext(path, line_number) + ": field " + std::to_string(i + 1) + " '" + fields[i] +
                      "' is not a number");
      return value;
    };
    // A decimal point in the first field is a TUM file with commas, not integer nanoseconds.
    const size_t first_digit = fields[0].find_first_not_of(' ');
    const std::string stamp = first_digit == std::string::npos ? "" : fields[0].substr(first_digit);
    char* end = nullptr;
    errno = 0;
    const long long t_ns = std::strtoll(stamp.c_str(), &end, 10);
    if (end == stamp.c_str() || std::string(end).find_first_not_of(" \t\r") != std::string::npos || errno == ERANGE)
      throw IoError(LineContext(path, line_number) + ": timestamp '" + fields[0] +
                    "' is not integer nanoseconds (EuRoC csv; a TUM file separates its fields with spaces)");
    const Eigen::Quaterniond q(number(4), number(5), number(6), number(7));
    if (!(std::abs(q.norm() - 1.0) <= 1e-3))  // also refuses NaN
      throw IoError(LineContext(path, line_number) + ": quaternion is not unit-norm");
    trajectory.push_back({t_ns, Rigid3d(q, Eigen::Vector3d(number(1), number(2), number(3)))});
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
