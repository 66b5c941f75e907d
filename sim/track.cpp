#include "track.hpp"

#include <cmath>
#include <numbers>
#include <random>

namespace dyntraj::race {

Eigen::Vector3d Gate::lateral() const {
  const Eigen::Vector3d horizontal = Eigen::Vector3d::UnitZ().cross(normal);
  const double norm = horizontal.norm();
  if (norm > 1e-6) return std::abs(norm - 1.0) < 1e-12 ? horizontal : horizontal / norm;
  return Eigen::Vector3d::UnitX().cross(normal).normalized();
}

Eigen::Vector3d Gate::up() const {
  if (normal.z() == 0.0) return Eigen::Vector3d::UnitZ();  // upright: exactly e3
  return normal.cross(lateral()).normalized();
}

double Gate::offset(double t) const {
  if (!dynamic || amplitude <= 0.0 || speed <= 0.0) return 0.0;
  if (profile == GateProfile::sine)
    return amplitude * std::sin(2.0 * std::numbers::pi * phase + speed / amplitude * t);
  // Period 4A/v: up from −A to +A, then back down.
  const double period = 4.0 * amplitude / speed;
  double u = std::fmod(t + phase, period);
  if (u < 0.0) u += period;
  const double travelled = u * speed;  // 0 .. 4A
  return travelled <= 2.0 * amplitude ? -amplitude + travelled : 3.0 * amplitude - travelled;
}

CrossingResult check_crossing(const Gate& gate, const Eigen::Vector3d& centre,
                              const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                              double body_radius, double near_radius) {
  return check_crossing(gate, centre, centre, from, to, body_radius, near_radius);
}

CrossingResult check_crossing(const Gate& gate, const Eigen::Vector3d& centre_from,
                              const Eigen::Vector3d& centre_to, const Eigen::Vector3d& from,
                              const Eigen::Vector3d& to, double body_radius, double near_radius) {
  CrossingResult result;
  const double d0 = gate.normal.dot(from - centre_from);
  const double d1 = gate.normal.dot(to - centre_to);
  if (!(d0 < 0.0 && d1 >= 0.0)) return result;
  const double fraction = d0 / (d0 - d1);
  const Eigen::Vector3d point = from + fraction * (to - from);
  const Eigen::Vector3d in_plane = point - (centre_from + fraction * (centre_to - centre_from));
  result.fraction = fraction;
  result.lateral = gate.lateral().dot(in_plane);
  result.vertical = gate.up().dot(in_plane);
  if (std::hypot(result.lateral, result.vertical) > near_radius) return result;
  const double half = 0.5 * gate.opening - body_radius;
  result.crossing = std::abs(result.lateral) <= half && std::abs(result.vertical) <= half
                        ? Crossing::pass
                        : Crossing::miss;
  return result;
}

double Track::lap_length() const {
  double length = 0.0;
  for (std::size_t i = 0; i < gates.size(); ++i)
    length += (gates[(i + 1) % gates.size()].nominal_centre - gates[i].nominal_centre).norm();
  return length;
}

Track make_stadium_track(std::uint64_t seed, int laps) {
  // A stadium: straights along y = ∓7 between x = 0 and x = 28, turns around (28, 0) and (0, 0).
  const double r = 7.0, c = std::sqrt(0.5);
  struct Spec {
    double x, y, z, nx, ny;
    bool dynamic;
  };
  const Spec specs[] = {
      {6.0, -r, 2.0, 1.0, 0.0, true},          {22.0, -r, 3.0, 1.0, 0.0, false},
      {28.0 + r * c, -r * c, 2.5, c, c, true}, {28.0 + r * c, r * c, 1.5, -c, c, false},
      {22.0, r, 2.0, -1.0, 0.0, true},         {6.0, r, 3.5, -1.0, 0.0, false},
      {-r * c, r * c, 2.5, -c, -c, true},      {-r * c, -r * c, 2.0, c, -c, false},
  };
  Track track;
  track.laps = laps;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  for (const Spec& s : specs) {
    Gate g;
    g.nominal_centre = {s.x, s.y, s.z};
    g.normal = Eigen::Vector3d(s.nx, s.ny, 0.0).normalized();
    g.dynamic = s.dynamic;
    // Drawn for every gate so adding a dynamic gate does not shift the others' phases.
    const double p = phase(rng) * 4.0 * g.amplitude / g.speed;
    if (g.dynamic) g.phase = p;
    track.gates.push_back(g);
  }
  track.start = {-2.0, -r, 2.0};
  track.finish = {2.0, -r, 2.0};
  return track;
}

}  // namespace dyntraj::race
