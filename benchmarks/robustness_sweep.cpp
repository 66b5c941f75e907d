// Numerical robustness sweep (docs/reliability.md): the solver with fixed segment times
// (solve_minimum_derivative) and allocate_times over extreme but legal inputs — coordinates up to
// ±1e4 m, segment times 0.01–100 s, 2–10000 waypoints, nearly coincident (1e-6 m), duplicate,
// collinear waypoints and sharp reversals, minimum acceleration, jerk and snap (s = 2, 3, 4), rest
// to rest. Every answer is checked, never trusted:
// - finite coefficients (evaluated at every joint);
// - waypoint error ‖p(t_i) − w_i‖ / max(1, max‖w‖) ≤ 1e-9;
// - continuity of derivatives 1..2s−2 at interior joints, the jump relative to the largest value of
//   that derivative on the trajectory (sampled at five points per segment), ≤ 1e-8
//   (docs/accuracy.md);
// - after allocation: the exact maxima (feasibility.hpp max_norm) of ‖v‖ and ‖a‖ within the limits
//   (1e-9 relative).
// An InvalidInput is a clear error; `infeasible` from allocate_times is a clear answer; anything
// else — another exception, a non-finite value, a check out of tolerance — counts against the
// family, and the first such case of each is printed below the table. Whole run ~15 s.
// Exits 1 if any case outside the documented limit was out of tolerance.
//   robustness_sweep [seed = 7]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "dyntraj/error.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/polynomial.hpp"
#include "dyntraj/time_allocation.hpp"

namespace {

using dyntraj::Minimize;
using dyntraj::PiecewisePolynomial;
using dyntraj::Waypoint;
using Eigen::Vector3d;

constexpr double kWaypointTolerance = 1e-9;
constexpr double kContinuityTolerance = 1e-8;
constexpr double kLimitTolerance = 1e-9;

enum class Geometry { random, offset, near_coincident, duplicate, collinear, reversals };

const char* name(Geometry g) {
  switch (g) {
    case Geometry::random:
      return "random";
    case Geometry::offset:
      return "near ±1e4 m, 10 m apart";
    case Geometry::near_coincident:
      return "nearly coincident (1e-6 m)";
    case Geometry::duplicate:
      return "duplicate (0 m)";
    case Geometry::collinear:
      return "collinear";
    case Geometry::reversals:
      return "sharp reversals (180°)";
  }
  return "?";
}

/// n waypoints of the family at coordinate scale `scale` [m], rest to rest for order s.
std::vector<Waypoint> make_waypoints(Geometry g, int n, double scale, int s, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto random_point = [&] { return Vector3d(u(rng), u(rng), u(rng)); };
  std::vector<Waypoint> w(n);
  const Vector3d direction = random_point().normalized();
  const Vector3d corner = scale * Vector3d(1.0, -1.0, 1.0);
  for (int i = 0; i < n; ++i) {
    w[i].id = i;
    switch (g) {
      case Geometry::random:
        w[i].position = scale * random_point();
        break;
      case Geometry::offset:
        w[i].position = corner + 10.0 * random_point();
        break;
      case Geometry::near_coincident:
        w[i].position = i == 0 ? Vector3d(scale * random_point())
                               : Vector3d(w[i - 1].position + 1e-6 * random_point().normalized());
        break;
      case Geometry::duplicate:
        w[i].position = i % 2 == 0 ? Vector3d(scale * random_point()) : w[i - 1].position;
        break;
      case Geometry::collinear:
        w[i].position = scale * (2.0 * i / std::max(1, n - 1) - 1.0 + 0.1 * u(rng)) * direction;
        break;
      case Geometry::reversals:
        w[i].position = (i % 2 == 0 ? scale : -scale) * direction;
        break;
    }
  }
  for (Waypoint* end : {&w.front(), &w.back()}) {
    end->velocity = Vector3d::Zero();
    if (s >= 3) end->acceleration = Vector3d::Zero();
    if (s >= 4) end->jerk = Vector3d::Zero();
  }
  return w;
}

/// Segment times: all `T`, or (T = 0) a log-uniform walk over [0.01, 100] s with neighbours within
/// 10× of each other (the range docs/accuracy.md states), or (T < 0) 0.01 s next to 100 s.
std::vector<double> make_times(double T, int segments, std::mt19937& rng) {
  std::vector<double> times(segments, T);
  if (T == 0.0) {
    std::uniform_real_distribution<double> step(-1.0, 1.0);
    double log_t = std::uniform_real_distribution<double>(-2.0, 2.0)(rng);
    for (double& t : times) {
      t = std::pow(10.0, log_t);
      log_t = std::clamp(log_t + step(rng), -2.0, 2.0);
    }
  } else if (T < 0.0) {
    for (int i = 0; i < segments; ++i) times[i] = i % 2 == 0 ? 0.01 : 100.0;
  }
  return times;
}

struct Errors {
  bool finite = true;
  double waypoint = 0.0;    // relative
  double continuity = 0.0;  // relative jump, worst order
  int worst_order = 0;
};

/// Checks a trajectory against its waypoints: finiteness, waypoint error, continuity of 1..2s−2.
Errors check(const PiecewisePolynomial& p, const std::vector<Waypoint>& w, int s) {
  Errors e;
  double scale = 1.0;
  for (const Waypoint& x : w) scale = std::max(scale, x.position.cwiseAbs().maxCoeff());
  const int segments = p.segment_count();
  const int count = p.coefficient_count();
  for (int i = 0; i <= segments; ++i) {
    const Vector3d at = p.evaluate(i < segments ? p.segment_start(i) : p.duration(), 0);
    if (!at.allFinite()) e.finite = false;
    e.waypoint = std::max(e.waypoint, (at - w[i].position).norm() / scale);
  }
  const auto at = [&](int segment, double tau, int order) {
    Vector3d d;
    for (int axis = 0; axis < 3; ++axis)
      d[axis] = dyntraj::detail::horner(p.coefficients(segment, axis), count, tau, order);
    return d;
  };
  for (int order = 1; order <= 2 * s - 2; ++order) {
    // The scale of this derivative: its largest norm at five points of every segment (at the joints
    // alone it can be 0 by symmetry, e.g. reversals, and the jump would be all rounding).
    double largest = 0.0, jump = 0.0;
    for (int i = 0; i < segments; ++i)
      for (const double f : {0.0, 0.25, 0.5, 0.75, 1.0})
        largest = std::max(largest, at(i, f * p.segment_duration(i), order).norm());
    for (int i = 0; i + 1 < segments; ++i) {
      const Vector3d left = at(i, p.segment_duration(i), order), right = at(i + 1, 0.0, order);
      if (!left.allFinite() || !right.allFinite()) e.finite = false;
      jump = std::max(jump, (left - right).norm());
    }
    const double relative = largest > 0.0 ? jump / largest : jump;
    if (relative > e.continuity) e.continuity = relative, e.worst_order = order;
  }
  if (!std::isfinite(e.waypoint) || !std::isfinite(e.continuity)) e.finite = false;
  return e;
}

struct Row {
  std::string mode, family, ranges;
  int cases = 0, good = 0, invalid = 0, infeasible = 0, wrong = 0;
  double waypoint = 0.0, continuity = 0.0, limit_ratio = 0.0;
  std::string first_wrong;
};

void record(Row& row, const Errors& e, double limit_ratio, const std::string& what) {
  ++row.cases;
  row.waypoint = std::max(row.waypoint, e.waypoint);
  row.continuity = std::max(row.continuity, e.continuity);
  row.limit_ratio = std::max(row.limit_ratio, limit_ratio);
  const bool ok = e.finite && e.waypoint <= kWaypointTolerance &&
                  e.continuity <= kContinuityTolerance && limit_ratio <= 1.0 + kLimitTolerance;
  if (ok) {
    ++row.good;
  } else {
    ++row.wrong;
    if (row.first_wrong.empty()) {
      char text[256];
      std::snprintf(text, sizeof text,
                    "%s: waypoint %.1e, continuity %.1e (order %d), limits %.6f%s", what.c_str(),
                    e.waypoint, e.continuity, e.worst_order, limit_ratio,
                    e.finite ? "" : ", not finite");
      row.first_wrong = text;
    }
  }
}

void print(const Row& r) {
  std::printf("| %s | %s | %s | %d | %d | %d | %d | %d | %.1e | %.1e | %s |\n", r.mode.c_str(),
              r.family.c_str(), r.ranges.c_str(), r.cases, r.good, r.invalid, r.infeasible, r.wrong,
              r.waypoint, r.continuity,
              r.limit_ratio > 0.0 ? std::to_string(r.limit_ratio).c_str() : "–");
  std::fflush(stdout);
}

std::string describe(Geometry g, int n, double scale, double T, int s) {
  char text[160];
  std::snprintf(text, sizeof text, "%s, n = %d, scale %g m, T = %s, s = %d", name(g), n, scale,
                T > 0    ? std::to_string(T).c_str()
                : T == 0 ? "mixed"
                         : "0.01|100",
                s);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  const unsigned seed = argc > 1 ? static_cast<unsigned>(std::strtoul(argv[1], nullptr, 10)) : 7u;
  std::mt19937 rng(seed);
  const auto started = std::chrono::steady_clock::now();
  const Geometry geometries[] = {Geometry::random,          Geometry::offset,
                                 Geometry::near_coincident, Geometry::duplicate,
                                 Geometry::collinear,       Geometry::reversals};
  const Minimize orders[] = {Minimize::acceleration, Minimize::jerk, Minimize::snap};
  std::vector<Row> rows;
  int wrong = 0;

  std::printf(
      "robustness sweep (seed %u); tolerances: waypoint %.0e relative to max(1 m, max "
      "|coordinate|), "
      "continuity %.0e relative, limits %.0e relative\n\n",
      seed, kWaypointTolerance, kContinuityTolerance, kLimitTolerance);
  std::printf(
      "| mode | family | ranges | cases | within tolerance | InvalidInput | infeasible | out of "
      "tolerance "
      "| worst waypoint error | worst continuity jump | worst max/limit |\n");
  std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");

  // 1. Fixed segment times.
  for (const Geometry g : geometries) {
    Row row{"fixed times", name(g),
            "n 2–10000, coordinates ≤ 1e4 m, T 0.01–100 s (uniform or mixed ≤ 10×), s 2–4"};
    for (const Minimize minimize : orders) {
      const int s = static_cast<int>(minimize);
      for (const int n : {2, 3, 10, 100, 1000, 10000})
        for (const double scale : {1.0, 100.0, 1e4})
          for (const double T : {0.01, 1.0, 100.0, 0.0}) {
            const auto w = make_waypoints(g, n, scale, s, rng);
            const auto times = make_times(T, n - 1, rng);
            const std::string what = describe(g, n, scale, T, s);
            try {
              const auto r = dyntraj::solve_minimum_derivative(w, times, minimize);
              record(row, check(r.trajectory, w, s), 0.0, what);
            } catch (const dyntraj::InvalidInput&) {
              ++row.cases, ++row.invalid;
            } catch (const std::exception& e) {
              ++row.cases, ++row.wrong;
              if (row.first_wrong.empty()) row.first_wrong = what + ": " + e.what();
            }
          }
    }
    print(row);
    rows.push_back(row);
  }
  {  // The documented limit (docs/accuracy.md): 0.01 s next to 100 s, ratio 1e4. Not counted as
     // wrong.
    Row row{"fixed times", "0.01 s next to 100 s (documented limit)",
            "n 3–1000, random, scale 1–1e4 m, s 2–4"};
    for (const Minimize minimize : orders) {
      const int s = static_cast<int>(minimize);
      for (const int n : {3, 10, 100, 1000})
        for (const double scale : {1.0, 100.0, 1e4}) {
          const auto w = make_waypoints(Geometry::random, n, scale, s, rng);
          const auto times = make_times(-1.0, n - 1, rng);
          try {
            const auto r = dyntraj::solve_minimum_derivative(w, times, minimize);
            record(row, check(r.trajectory, w, s), 0.0,
                   describe(Geometry::random, n, scale, -1.0, s));
          } catch (const dyntraj::InvalidInput&) {
            ++row.cases, ++row.invalid;  // the solver refusing what it cannot represent
          }
        }
    }
    print(row);
    row.wrong = 0;  // reported, not failed: see docs/accuracy.md
    rows.push_back(row);
  }

  // 2. allocate_times under v_max = a_max = 5 (durations follow from the geometry).
  for (const Geometry g : geometries) {
    Row row{"allocate_times", name(g),
            "n 2–1000 (10000 once), coordinates ≤ 1e4 m, v, a ≤ 5, s 2–4"};
    for (const Minimize minimize : orders) {
      const int s = static_cast<int>(minimize);
      for (const int n : {2, 3, 10, 100, 1000, 10000})
        for (const double scale : {1.0, 100.0, 1e4}) {
          if (n == 10000 && !(scale == 100.0 && minimize == Minimize::snap))
            continue;  // one large case
          const auto w = make_waypoints(g, n, scale, s, rng);
          dyntraj::TimeAllocationOptions options;
          options.limits = {5.0, 5.0, std::nullopt};
          options.minimize = minimize;
          const std::string what = describe(g, n, scale, 1.0, s);
          try {
            const auto r = dyntraj::allocate_times(w, options);
            if (!r.ok()) {
              ++row.cases, ++row.infeasible;
              continue;
            }
            const double v = dyntraj::max_norm(r.trajectory, 1).value / options.limits.velocity;
            const double a = dyntraj::max_norm(r.trajectory, 2).value / options.limits.acceleration;
            record(row, check(r.trajectory, w, s), std::max(v, a), what);
          } catch (const dyntraj::InvalidInput&) {
            ++row.cases, ++row.invalid;
          } catch (const std::exception& e) {
            ++row.cases, ++row.wrong;
            if (row.first_wrong.empty()) row.first_wrong = what + ": " + e.what();
          }
        }
    }
    print(row);
    rows.push_back(row);
  }

  std::printf("\n");
  for (const Row& r : rows) {
    wrong += r.wrong;
    if (!r.first_wrong.empty())
      std::printf("first out of tolerance (%s, %s): %s\n", r.mode.c_str(), r.family.c_str(),
                  r.first_wrong.c_str());
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("%d cases out of tolerance (the documented limit left out); %.0f s wall time\n",
              wrong, wall);
  return wrong == 0 ? 0 : 1;
}
