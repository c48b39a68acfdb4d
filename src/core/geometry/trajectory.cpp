#include "core/geometry/trajectory.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"

namespace higs {
namespace {

[[noreturn]] void fail(const std::string& path, size_t line, const std::string& msg) {
  throw Error("trajectory file '" + path + "' line " + std::to_string(line) + ": " + msg);
}

// Splits on whitespace and commas; numbers are parsed with strtod (so
// scientific notation works); any other token is an error.
std::vector<double> parse_numbers(const std::string& text, const std::string& path, size_t line) {
  std::vector<double> out;
  const char* p = text.c_str();
  while (*p) {
    while (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r') ++p;
    if (!*p) break;
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(p, &end);
    if (end == p || errno == ERANGE || !std::isfinite(v)) {
      std::string token(p, std::strcspn(p, " \t,\r"));
      fail(path, line, end != p && errno != ERANGE ? "pose has NaN or inf ('" + token + "')"
                                                   : "cannot parse number '" + token + "'");
    }
    out.push_back(v);
    p = end;
    if (*p && *p != ' ' && *p != '\t' && *p != ',' && *p != '\r') {
      fail(path, line, "unexpected character '" + std::string(1, *p) + "'");
    }
  }
  return out;
}

bool is_blank_or_comment(const std::string& s) {
  const size_t k = s.find_first_not_of(" \t\r");
  return k == std::string::npos || s[k] == '#' || s[k] == '%';
}

// Calls fn(text, line_number) for each line of `path` that is not blank or a comment.
template <class Fn>
void for_each_line(const std::string& path, Fn fn) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open trajectory file '" + path + "'");
  std::string s;
  size_t line = 0;
  while (std::getline(in, s)) {
    ++line;
    if (is_blank_or_comment(s)) continue;
    fn(s, line);
  }
}

Eigen::Matrix4d pose_from(const Eigen::Vector3d& t, const Eigen::Quaterniond& q,
                          const std::string& path, size_t line) {
  // Written quaternions are unit up to print precision; one far from it is a
  // corrupt line, not a rotation to normalise.
  const double n = q.norm();
  if (!(n > 1e-6)) fail(path, line, "quaternion has zero norm");
  if (std::abs(n - 1.0) > 1e-2) fail(path, line, "quaternion norm " + std::to_string(n) + " is not 1");
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

}  // namespace

Trajectory Trajectory::subset(const std::vector<size_t>& indices) const {
  Trajectory out;
  out.timestamps_s.reserve(indices.size());
  out.T_world_sensor.reserve(indices.size());
  for (size_t i : indices) {
    out.timestamps_s.push_back(timestamps_s.at(i));
    out.T_world_sensor.push_back(T_world_sensor.at(i));
  }
  return out;
}

Trajectory read_tum_trajectory(const std::string& path) {
  Trajectory traj;
  for_each_line(path, [&](const std::string& s, size_t line) {
    const std::vector<double> v = parse_numbers(s, path, line);
    if (v.size() != 8) {
      fail(path, line, "expected 8 numbers 'timestamp tx ty tz qx qy qz qw', got " +
                           std::to_string(v.size()));
    }
    traj.timestamps_s.push_back(v[0]);
    // Eigen's constructor order is (w, x, y, z); TUM stores w last.
    traj.T_world_sensor.push_back(
        pose_from({v[1], v[2], v[3]}, Eigen::Quaterniond(v[7], v[4], v[5], v[6]), path, line));
  });
  return traj;
}

void write_tum_trajectory(const std::string& path, const Trajectory& trajectory) {
  if (trajectory.timestamps_s.size() != trajectory.T_world_sensor.size()) {
    throw Error("write_tum_trajectory '" + path + "': " +
                std::to_string(trajectory.timestamps_s.size()) + " timestamps for " +
                std::to_string(trajectory.T_world_sensor.size()) + " poses");
  }
  std::ostringstream out;
  out << "# timestamp tx ty tz qx qy qz qw\n";
  char buf[256];
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const Eigen::Matrix4d& T = trajectory.T_world_sensor[i];
    Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
    q.normalize();
    if (q.w() < 0) q.coeffs() *= -1.0;  // one canonical sign per rotation
    std::snprintf(buf, sizeof(buf), "%.9f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n",
                  trajectory.timestamps_s[i], T(0, 3), T(1, 3), T(2, 3), q.x(), q.y(), q.z(),
                  q.w());
    out << buf;
  }
  write_file_atomic(path, out.str());
}

void write_kitti_trajectory(const std::string& path, const Trajectory& trajectory) {
  std::ostringstream out;
  char buf[320];
  for (const Eigen::Matrix4d& T : trajectory.T_world_sensor) {
    std::snprintf(buf, sizeof(buf), "%.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e %.9e\n", T(0, 0),
                  T(0, 1), T(0, 2), T(0, 3), T(1, 0), T(1, 1), T(1, 2), T(1, 3), T(2, 0), T(2, 1), T(2, 2),
                  T(2, 3));
    out << buf;
  }
  write_file_atomic(path, out.str());
}

Trajectory read_kitti_trajectory(const std::string& path, const std::string& times_path) {
  Trajectory traj;
  for_each_line(path, [&](const std::string& s, size_t line) {
    const std::vector<double> v = parse_numbers(s, path, line);
    if (v.size() != 12) {
      fail(path, line, "expected 12 numbers (row-major 3x4 pose), got " + std::to_string(v.size()));
    }
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) T(r, c) = v[4 * r + c];
    traj.T_world_sensor.push_back(T);
  });
  if (times_path.empty()) {
    for (size_t i = 0; i < traj.size(); ++i) traj.timestamps_s.push_back(static_cast<double>(i));
    return traj;
  }
  for_each_line(times_path, [&](const std::string& s, size_t line) {
    const std::vector<double> v = parse_numbers(s, times_path, line);
    if (v.size() != 1) fail(times_path, line, "expected one timestamp per line");
    traj.timestamps_s.push_back(v[0]);
  });
  if (traj.timestamps_s.size() != traj.size()) {
    throw Error("KITTI times file '" + times_path + "' has " +
                std::to_string(traj.timestamps_s.size()) + " stamps for " +
                std::to_string(traj.size()) + " poses in '" + path + "'");
  }
  return traj;
}

Trajectory read_euroc_groundtruth(const std::string& path) {
  Trajectory traj;
  for_each_line(path, [&](const std::string& s, size_t line) {
    // The stamp is an integer in nanoseconds: split it exactly into seconds
    // and the remainder, because 1.4e18 ns does not fit a double's mantissa.
    char* end = nullptr;
    errno = 0;
    const long long ns = std::strtoll(s.c_str(), &end, 10);
    if (end == s.c_str() || errno == ERANGE || (*end != ',' && *end != ' ')) {
      fail(path, line, "expected an integer nanosecond timestamp first");
    }
    const std::vector<double> v = parse_numbers(end, path, line);
    if (v.size() < 7) {
      fail(path, line, "expected 'timestamp, px, py, pz, qw, qx, qy, qz, ...', got " +
                           std::to_string(v.size() + 1) + " columns");
    }
    traj.timestamps_s.push_back(static_cast<double>(ns / 1000000000LL) +
                                static_cast<double>(ns % 1000000000LL) * 1e-9);
    traj.T_world_sensor.push_back(
        pose_from({v[0], v[1], v[2]}, Eigen::Quaterniond(v[3], v[4], v[5], v[6]), path, line));
  });
  return traj;
}

std::vector<std::pair<size_t, size_t>> associate_timestamps(const std::vector<double>& a,
                                                            const std::vector<double>& b,
                                                            double max_diff_s, double offset_s) {
  std::vector<size_t> order(b.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t x, size_t y) { return b[x] < b[y]; });
  std::vector<double> sorted_b(b.size());
  for (size_t k = 0; k < b.size(); ++k) sorted_b[k] = b[order[k]] + offset_s;

  // Candidates within the window, then greedy by increasing difference.
  struct Candidate {
    double diff;
    size_t i, j;
  };
  std::vector<Candidate> cand;
  for (size_t i = 0; i < a.size(); ++i) {
    auto it = std::lower_bound(sorted_b.begin(), sorted_b.end(), a[i] - max_diff_s);
    for (; it != sorted_b.end() && *it < a[i] + max_diff_s; ++it) {
      const double d = std::abs(a[i] - *it);
      if (d < max_diff_s) cand.push_back({d, i, order[it - sorted_b.begin()]});
    }
  }
  std::stable_sort(cand.begin(), cand.end(),
                   [](const Candidate& x, const Candidate& y) { return x.diff < y.diff; });
  std::vector<char> used_a(a.size(), 0), used_b(b.size(), 0);
  std::vector<std::pair<size_t, size_t>> out;
  for (const Candidate& c : cand) {
    if (used_a[c.i] || used_b[c.j]) continue;
    used_a[c.i] = used_b[c.j] = 1;
    out.emplace_back(c.i, c.j);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::pair<Trajectory, Trajectory> associate(const Trajectory& ref, const Trajectory& est,
                                            double max_diff_s, double offset_s) {
  const auto pairs = associate_timestamps(ref.timestamps_s, est.timestamps_s, max_diff_s, offset_s);
  std::vector<size_t> ia, ib;
  for (const auto& p : pairs) {
    ia.push_back(p.first);
    ib.push_back(p.second);
  }
  return {ref.subset(ia), est.subset(ib)};
}

}  // namespace higs
