// dyntraj against the time-optimal point-mass planner of Teissing et al. (ctu-mrs/pmm_uav_planner,
// "Real-Time Planning of Minimum-Time Trajectories for Agile UAV Flight", RA-L 2024) on the seeded
// race courses of support/race_courses.hpp, both sides in one run. The peer is not part of
// dyntraj: benchmarks/CMakeLists.txt builds this file only with -DDYNTRAJ_PMM_SOURCE=<checkout>.
//
//   pmm_courses [--repetitions N] [--per-bucket N] [--output FILE.json]
//       Markdown tables on stdout, every course's figures as JSON in FILE.
//   pmm_courses --scenario FILE.json [--scenario FILE.json ...] [--thrust-fraction F]
//       the peer's duration through a scenario's gate centres (start, gates × laps, finish, at
//       rest at both ends) under F × the vehicle's thrust limit (default 1), per lap, beside
//       dyntraj's.
//
// Two conditions: (a) collective thrust ‖a + g e3‖ ≤ 3.3 g with g = 9.81 m/s²; (b) ‖a‖ ≤ 32.36
// m/s² without gravity. The speed limit is 100 m/s on both sides (it never binds), no jerk limit.
// Every maximum and the lowest point are exact on both sides: the peer's trajectory is piecewise
// constant acceleration per axis, read from its segment data; dyntraj's from its polynomials.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <streambuf>
#include <string>
#include <string_view>
#include <vector>

#include "common.hpp"
#include "dyntraj/detail/real_roots.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/time_allocation.hpp"
#include "pmm_mg_trajectory3d.hpp"
#include "support/race_courses.hpp"

namespace {

using dyntraj::Minimize;
using dyntraj::Waypoint;
using Json = nlohmann::json;

constexpr double kGravity = 9.81;      ///< [m/s²] both sides
constexpr double kSpeedLimit = 100.0;  ///< [m/s] never binds on a 30 m hall
constexpr double kFloor = 0.3;         ///< [m] position_min[2] of the floor runs

/// The peer prints progress and warnings on std::cout; this swallows them while it runs.
class NullBuffer : public std::streambuf {
 protected:
  int overflow(int c) override { return c; }
};

class QuietCout {
 public:
  QuietCout() : previous_(std::cout.rdbuf(&null_)) {}
  ~QuietCout() { std::cout.rdbuf(previous_); }
  QuietCout(const QuietCout&) = delete;
  QuietCout& operator=(const QuietCout&) = delete;

 private:
  NullBuffer null_;
  std::streambuf* previous_;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double median(std::vector<double> x) {
  if (x.empty()) return 0.0;
  std::sort(x.begin(), x.end());
  const std::size_t n = x.size();
  return n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/// A limit condition: the peer's (acceleration-norm bound, gravity) and dyntraj's limits.
struct Condition {
  std::string name;
  double peer_norm = 0.0;     ///< [m/s²] bound on ‖a − g_vec‖
  double peer_gravity = 0.0;  ///< [m/s²] the peer's G
  dyntraj::DynamicLimits limits;
  bool thrust = false;  ///< the limit is the thrust (else ‖a‖)
  [[nodiscard]] double limit() const { return peer_norm; }
};

Condition thrust_condition(double thrust_to_weight) {
  Condition c;
  c.name = "thrust";
  c.thrust = true;
  c.peer_norm = thrust_to_weight * kGravity;
  c.peer_gravity = kGravity;
  c.limits.velocity = kSpeedLimit;
  c.limits.acceleration = c.peer_norm + kGravity;  // ‖a‖ ≤ c + g always: never binds
  c.limits.thrust_max = c.peer_norm;
  c.limits.gravity = kGravity;
  return c;
}

Condition acceleration_condition(double a_max) {
  Condition c;
  c.name = "acceleration";
  c.peer_norm = a_max;
  c.peer_gravity = 0.0;
  c.limits.velocity = kSpeedLimit;
  c.limits.acceleration = a_max;
  return c;
}

/// One planned trajectory, either side.
struct Outcome {
  bool ok = false;
  std::string status;
  double duration = 0.0;              ///< [s]
  double seconds = 0.0;               ///< median wall time of the planning call [s]
  double min_z = 0.0;                 ///< exact lowest point [m]
  double worst = 0.0;                 ///< exact max of the limited quantity / its limit
  double usage = 0.0;                 ///< time average of the limited quantity / its limit
  std::vector<double> segment_times;  ///< [s]
  // Peer only: its own check, the largest mismatch of its pieces (positions re-integrated, and
  // the three axes' segment durations), and the largest |a| per axis [m/s²].
  bool peer_check = true;
  double position_error = 0.0, sync_error = 0.0;
  std::array<double, 3> axis_acceleration{};
  double max_acceleration = 0.0, max_thrust = 0.0;  ///< dyntraj's exact maxima [m/s²]
  double sampled_worst = 0.0;      ///< dyntraj: max of the 1 ms samples / limit, a cross-check
  double rejected_duration = 0.0;  ///< [s] peer: its recommended call's, where that failed a check
};

// ---- the peer --------------------------------------------------------------------------------

/// The peer's planner with the parameters of its config/planner/planner_config.yaml (its
/// recommended ones); start and end at rest, velocities at the waypoints optimised.
/// second_round = false skips its second optimisation round (the one run with the thrust
/// decomposition), keeping the first round's velocities decomposed under the same limit.
pmm::PMM_MG_Trajectory3D plan_peer(const std::vector<pmm::Vector<3>>& points, const Condition& c,
                                   bool second_round = true) {
  pmm::G = c.peer_gravity;
  pmm::GVEC = {0.0, 0.0, -c.peer_gravity};
  const pmm::Vector<3> rest = pmm::Vector<3>::Zero();
  return pmm::PMM_MG_Trajectory3D(points, rest, rest, c.peer_norm, kSpeedLimit,
                                  /*dT_precision=*/1e-3, /*GD_max_iter=*/30, /*GD_alpha=*/10.0,
                                  /*GD_alpha_red_fctr=*/0.2, /*GD_alpha_min_thr=*/1e-3,
                                  /*TD_max_iter=*/20, /*TD_acc_precision=*/0.01,
                                  /*scnd_round_optim=*/second_round, /*GD_max_iter_2nd_rnd=*/10,
                                  /*GD_alpha_2nd_rnd=*/35.0, /*GD_alpha_red_fctr_2nd_rnd=*/0.1,
                                  /*GD_alpha_min_thr_2nd_rnd=*/1e-2, /*drag=*/false,
                                  /*debug=*/false);
}

/// Exact figures of the peer's trajectory from its pieces: per segment s and axis, piece k ∈ {0,
/// 1, 2} starts at _p[3s+k], _v[3s+k] with constant acceleration _a[3s+k] for _dt[3s+k].
void analyse_peer(pmm::PMM_MG_Trajectory3D& t, const std::vector<pmm::Vector<3>>& points,
                  const Condition& c, Outcome& o) {
  o.duration = t.duration();
  o.min_z = points.front()[2];
  double usage_integral = 0.0;
  for (int s = 0; s < t.n_segments; ++s) {
    std::array<double, 3> axis_duration{};
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < 3; ++k) {
        const int piece = 3 * s + k;
        const double p = t._p[piece][axis], v = t._v[piece][axis], a = t._a[piece][axis];
        const double dt = t._dt[piece][axis];
        o.axis_acceleration[axis] = std::max(o.axis_acceleration[axis], std::abs(a));
        axis_duration[axis] += dt;
        const double end_p = p + v * dt + 0.5 * a * dt * dt;
        o.position_error = std::max(o.position_error, std::abs(end_p - t._p[piece + 1][axis]));
        if (axis == 2) {
          o.min_z = std::min({o.min_z, p, end_p});
          if (a != 0.0 && -v / a > 0.0 && -v / a < dt)
            o.min_z = std::min(o.min_z, p - v * v / a / 2);
        }
      }
      o.position_error =
          std::max(o.position_error, std::abs(t._p[3 * s + 3][axis] - points[s + 1][axis]));
    }
    const double shortest = *std::min_element(axis_duration.begin(), axis_duration.end());
    const double longest = *std::max_element(axis_duration.begin(), axis_duration.end());
    o.sync_error = std::max(o.sync_error, longest - shortest);
    o.segment_times.push_back(axis_duration[0]);
    // The acceleration vector is constant between the axes' switch times.
    std::vector<double> cuts = {0.0, shortest};
    for (int axis = 0; axis < 3; ++axis) {
      const double t1 = t._dt[3 * s][axis], t2 = t1 + t._dt[3 * s + 1][axis];
      for (double x : {t1, t2})
        if (x > 0.0 && x < shortest) cuts.push_back(x);
    }
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
      const double width = cuts[i + 1] - cuts[i];
      if (!(width > 1e-12)) continue;
      const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
      Eigen::Vector3d a;
      for (int axis = 0; axis < 3; ++axis) {
        const double t1 = t._dt[3 * s][axis], t2 = t1 + t._dt[3 * s + 1][axis];
        a[axis] = t._a[3 * s + (mid < t1 ? 0 : mid < t2 ? 1 : 2)][axis];
      }
      a[2] += c.peer_gravity;  // a − g_vec: the thrust (a itself without gravity)
      const double ratio = a.norm() / c.limit();
      o.worst = std::max(o.worst, ratio);
      usage_integral += ratio * width;
    }
  }
  o.usage = o.duration > 0.0 ? usage_integral / o.duration : 0.0;
}

/// Its own check (checkTrajectory) and ours: every piece re-integrated meets the next within 1 mm.
bool peer_valid(pmm::PMM_MG_Trajectory3D& t, const std::vector<pmm::Vector<3>>& points,
                const Condition& c, Outcome& o) {
  o = Outcome{};
  if (!t._exists || t.n_segments_filled != t.n_segments || t.n_segments <= 0) return false;
  {
    QuietCout quiet;
    o.peer_check = t.checkTrajectory(false);
  }
  o.ok = true;
  analyse_peer(t, points, c, o);
  return o.peer_check && o.position_error <= 1e-3 && o.sync_error <= 1e-3;
}

/// The peer's recommended call, timed; where its trajectory fails a check (its second round can
/// leave an axis whose pieces do not connect), the same call without the second round, untimed.
Outcome run_peer(const std::vector<Waypoint>& w, const Condition& c, int repetitions) {
  std::vector<pmm::Vector<3>> points;
  for (const Waypoint& x : w) points.push_back(x.position);
  std::vector<double> times;
  std::optional<pmm::PMM_MG_Trajectory3D> t;
  for (int r = 0; r < repetitions; ++r) {
    QuietCout quiet;
    const auto start = std::chrono::steady_clock::now();
    t.emplace(plan_peer(points, c));
    times.push_back(seconds_since(start));
  }
  Outcome o;
  if (peer_valid(*t, points, c, o)) {
    o.status = "ok";
  } else {
    const double rejected = t->duration();
    {
      QuietCout quiet;
      t.emplace(plan_peer(points, c, false));
    }
    const bool valid = peer_valid(*t, points, c, o);
    o.ok = valid;
    o.status = valid ? "first round only" : "invalid";
    o.rejected_duration = rejected;
  }
  o.seconds = median(times);
  return o;
}

// ---- dyntraj ---------------------------------------------------------------------------------

struct Method {
  const char* name;
  Minimize minimize;
  double aggressiveness;
  bool floor;
};

constexpr std::array<Method, 6> kMethods = {{
    {"dyntraj snap, α = 0", Minimize::snap, 0.0, false},
    {"dyntraj jerk, α = 0", Minimize::jerk, 0.0, false},
    {"dyntraj snap, α = 1", Minimize::snap, 1.0, false},
    {"dyntraj jerk, α = 1", Minimize::jerk, 1.0, false},
    {"dyntraj snap, α = 1, floor 0.3 m", Minimize::snap, 1.0, true},
    {"dyntraj jerk, α = 1, floor 0.3 m", Minimize::jerk, 1.0, true},
}};

/// Exact lowest z of a piecewise polynomial: per segment, the ends and the real roots of ż
/// (in normalised time u = τ/T, as the library's own maxima).
double lowest_z(const dyntraj::PiecewisePolynomial& p) {
  double lowest = p.evaluate(0.0, 0)[2];
  const int count = p.coefficient_count();
  double c[dyntraj::PiecewisePolynomial::kMaxCoefficients],
      d[dyntraj::PiecewisePolynomial::kMaxCoefficients],
      roots[dyntraj::PiecewisePolynomial::kMaxCoefficients];
  for (int i = 0; i < p.segment_count(); ++i) {
    const double T = p.segment_duration(i);
    const double* a = p.coefficients(i, 2);
    double power = 1.0;
    for (int j = 0; j < count; ++j, power *= T) c[j] = a[j] * power;
    const auto z = [&](double u) {
      double r = 0.0;
      for (int j = count - 1; j >= 0; --j) r = r * u + c[j];
      return r;
    };
    lowest = std::min({lowest, z(0.0), z(1.0)});
    for (int j = 0; j + 1 < count; ++j) d[j] = (j + 1) * c[j + 1];
    const int found = dyntraj::detail::real_roots_in(d, count - 1, 0.0, 1.0, roots);
    for (int r = 0; r < found; ++r) lowest = std::min(lowest, z(roots[r]));
  }
  return lowest;
}

Outcome run_dyntraj(const std::vector<Waypoint>& w, const Condition& c, const Method& m,
                    int repetitions) {
  dyntraj::TimeAllocationOptions options;
  options.limits = c.limits;
  if (m.floor) options.limits.position_min[2] = kFloor;
  options.minimize = m.minimize;
  options.aggressiveness = m.aggressiveness;
  Outcome o;
  std::vector<double> times;
  dyntraj::TimeAllocationResult r;
  for (int k = 0; k < repetitions; ++k) {
    const auto start = std::chrono::steady_clock::now();
    r = dyntraj::allocate_times(w, options);
    times.push_back(seconds_since(start));
  }
  o.seconds = median(times);
  o.ok = r.ok();
  o.status = std::string(dyntraj::to_string(r.status));
  if (!o.ok) return o;
  o.duration = r.duration;
  o.segment_times = r.segment_times;
  o.min_z = lowest_z(r.trajectory);
  o.worst = (c.thrust ? r.max_thrust : r.max_acceleration) / c.limit();
  o.max_acceleration = r.max_acceleration;
  o.max_thrust = r.max_thrust;
  // Mean usage: 1 ms samples of the limited quantity.
  const int samples = std::max(2, static_cast<int>(o.duration / 1e-3));
  double sum = 0.0;
  for (int k = 0; k < samples; ++k) {
    Eigen::Vector3d a = r.trajectory.evaluate((k + 0.5) * o.duration / samples, 2);
    if (c.thrust) a[2] += c.limits.gravity;
    sum += a.norm() / c.limit();
    o.sampled_worst = std::max(o.sampled_worst, a.norm() / c.limit());
  }
  o.usage = sum / samples;
  return o;
}

// ---- course set ------------------------------------------------------------------------------

struct Group {
  std::string name;
  int lo, hi;  ///< waypoint counts
};

const std::vector<Group> kGroups = {
    {"8–12", 8, 12}, {"13–20", 13, 20}, {"21–30", 21, 30}, {"all", 8, 30}};

Json outcome_json(const Outcome& o) {
  Json j = {{"ok", o.ok},
            {"status", o.status},
            {"duration", o.duration},
            {"seconds", o.seconds},
            {"min_z", o.min_z},
            {"worst_limit_ratio", o.worst},
            {"mean_usage", o.usage},
            {"segment_times", o.segment_times}};
  if (o.rejected_duration > 0.0) j["rejected_duration"] = o.rejected_duration;
  if (o.sampled_worst > 0.0) j["sampled_limit_ratio"] = o.sampled_worst;
  if (o.max_acceleration > 0.0) {
    j["max_acceleration"] = o.max_acceleration;
    j["max_thrust"] = o.max_thrust;
  }
  return j;
}

std::string fmt(const char* format, double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, x);
  return buffer;
}

int run_courses(int repetitions, int per_bucket, const std::string& output) {
  const auto courses = dyntraj::bench::race_courses(per_bucket);
  // Extra courses of exactly 30 waypoints for the planning time at the largest size.
  std::vector<dyntraj::bench::RaceCourse> largest;
  for (int k = 0; k < 6; ++k)
    largest.push_back(
        {1000 + k, dyntraj::bench::race_course(30, 7000 + static_cast<std::uint64_t>(k))});
  const std::vector<Condition> conditions = {thrust_condition(3.3), acceleration_condition(32.36)};

  struct Row {
    int course, n;
    std::size_t condition;
    Outcome peer;
    std::array<Outcome, kMethods.size()> dyn;
  };
  std::vector<Row> rows, timing_rows;
  const auto run_set = [&](const std::vector<dyntraj::bench::RaceCourse>& set,
                           std::vector<Row>& out) {
    for (const auto& course : set)
      for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
        Row row{course.index, static_cast<int>(course.waypoints.size()), ci, {}, {}};
        row.peer = run_peer(course.waypoints, conditions[ci], repetitions);
        for (std::size_t m = 0; m < kMethods.size(); ++m)
          row.dyn[m] = run_dyntraj(course.waypoints, conditions[ci], kMethods[m], repetitions);
        out.push_back(std::move(row));
      }
  };
  run_set(courses, rows);
  run_set(largest, timing_rows);

  // Turn statistics of the set, to show it is what it claims.
  int turns = 0, sharp = 0;
  for (const auto& course : courses)
    for (std::size_t i = 1; i + 1 < course.waypoints.size(); ++i) {
      const Eigen::Vector3d a = course.waypoints[i].position - course.waypoints[i - 1].position;
      const Eigen::Vector3d b = course.waypoints[i + 1].position - course.waypoints[i].position;
      const double angle = std::acos(std::clamp(a.dot(b) / a.norm() / b.norm(), -1.0, 1.0));
      ++turns;
      if (angle >= 0.5 * std::numbers::pi) ++sharp;
    }

  Json doc;
  doc["courses"] = Json::array();
  for (const auto& course : courses) {
    Json points = Json::array();
    for (const auto& w : course.waypoints)
      points.push_back({w.position[0], w.position[1], w.position[2]});
    doc["courses"].push_back({{"index", course.index}, {"waypoints", points}});
  }
  const auto rows_json = [&](const std::vector<Row>& set) {
    Json out = Json::array();
    for (const Row& r : set) {
      Json j = {
          {"course", r.course}, {"waypoints", r.n}, {"condition", conditions[r.condition].name}};
      j["peer"] = outcome_json(r.peer);
      j["peer"]["own_check"] = r.peer.peer_check;
      j["peer"]["position_error"] = r.peer.position_error;
      j["peer"]["sync_error"] = r.peer.sync_error;
      j["peer"]["max_axis_acceleration"] = r.peer.axis_acceleration;
      for (std::size_t m = 0; m < kMethods.size(); ++m)
        j["dyntraj"][kMethods[m].name] = outcome_json(r.dyn[m]);
      out.push_back(j);
    }
    return out;
  };
  doc["results"] = rows_json(rows);
  doc["timing_30"] = rows_json(timing_rows);

  // Summary: per condition, group and method.
  std::printf(
      "%zu courses (%d per size bucket, seed 2024), %d of %d turns ≥ 90°; %d repetitions per "
      "call, median wall time; plus %zu courses of 30 waypoints for the last table.\n\n",
      courses.size(), per_bucket, sharp, turns, repetitions, largest.size());
  std::printf(
      "| limit | waypoints | method | mean duration [s] | / peer, mean | / peer, max | vs no "
      "floor, mean, max | ms per plan | time / peer | lowest z [m] | max limit ratio | mean "
      "usage | failed |\n");
  std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  Json summary = Json::array();
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    const std::string limit = conditions[ci].thrust ? "thrust ≤ 3.3 g" : "‖a‖ ≤ 32.36";
    for (const Group& g : kGroups) {
      std::vector<const Row*> in;
      for (const Row& r : rows)
        if (r.condition == ci && r.n >= g.lo && r.n <= g.hi) in.push_back(&r);
      const auto print = [&](const std::string& method, auto pick,
                             std::optional<std::size_t> base) {
        double duration = 0.0, ratio = 0.0, worst_ratio = 0.0, ms = 0.0, peer_ms = 0.0;
        double floor_ratio = 0.0, floor_worst = 0.0, lowest = 1e9, worst = 0.0, usage = 0.0;
        int ok = 0, failed = 0;
        for (const Row* r : in) {
          const Outcome& o = pick(*r);
          ms += o.seconds * 1e3;
          peer_ms += r->peer.seconds * 1e3;
          if (!o.ok || !r->peer.ok) {
            ++failed;
            continue;
          }
          ++ok;
          duration += o.duration;
          ratio += o.duration / r->peer.duration;
          worst_ratio = std::max(worst_ratio, o.duration / r->peer.duration);
          if (base && r->dyn[*base].ok) {
            const double f = o.duration / r->dyn[*base].duration;
            floor_ratio += f;
            floor_worst = std::max(floor_worst, f);
          }
          lowest = std::min(lowest, o.min_z);
          worst = std::max(worst, o.worst);
          usage += o.usage;
        }
        const double n = std::max(ok, 1);
        std::printf(
            "| %s | %s | %s | %.3f | %.4f | %.4f | %s | %.2f | %.2f | %.3f | %.4f | %.3f | %d |\n",
            limit.c_str(), g.name.c_str(), method.c_str(), duration / n, ratio / n, worst_ratio,
            base ? (fmt("%.4f", floor_ratio / n) + ", " + fmt("%.4f", floor_worst)).c_str() : "—",
            ms / std::max<std::size_t>(in.size(), 1), ms / peer_ms, lowest, worst, usage / n,
            failed);
        summary.push_back({{"condition", conditions[ci].name},
                           {"group", g.name},
                           {"method", method},
                           {"mean_duration", duration / n},
                           {"ratio_mean", ratio / n},
                           {"ratio_max", worst_ratio},
                           {"floor_ratio_mean", base ? floor_ratio / n : 1.0},
                           {"floor_ratio_max", base ? floor_worst : 1.0},
                           {"ms_per_plan", ms / std::max<std::size_t>(in.size(), 1)},
                           {"time_ratio", ms / peer_ms},
                           {"lowest_z", lowest},
                           {"max_limit_ratio", worst},
                           {"mean_usage", usage / n},
                           {"failed", failed}});
      };
      print(
          "peer (pmm_uav_planner)", [](const Row& r) -> const Outcome& { return r.peer; },
          std::nullopt);
      for (std::size_t m = 0; m < kMethods.size(); ++m)
        print(
            kMethods[m].name, [m](const Row& r) -> const Outcome& { return r.dyn[m]; },
            kMethods[m].floor ? std::optional<std::size_t>(m - 2) : std::nullopt);
    }
  }
  doc["summary"] = summary;

  // Peer validity over the whole set, per condition.
  Json validity = Json::array();
  std::printf("\n");
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    int plans = 0, fallback = 0, invalid = 0;
    double position_error = 0.0, sync_error = 0.0, peer_worst = 0.0;
    for (const auto* set : {&rows, &timing_rows})
      for (const Row& r : *set) {
        if (r.condition != ci) continue;
        ++plans;
        fallback += r.peer.status == "first round only";
        invalid += !r.peer.ok;
        if (!r.peer.ok) continue;
        position_error = std::max(position_error, r.peer.position_error);
        sync_error = std::max(sync_error, r.peer.sync_error);
        peer_worst = std::max(peer_worst, r.peer.worst);
      }
    std::printf(
        "Peer, %s: of %d plans %d failed a check with its recommended parameters and are its "
        "first round only (second round off, untimed), %d invalid either way; the trajectories "
        "used meet every next piece within %.1g m, their three axes' segment durations agree "
        "within %.1g s, limit reached to a ratio of %.5f.\n",
        conditions[ci].name.c_str(), plans, fallback, invalid, position_error, sync_error,
        peer_worst);
    validity.push_back({{"condition", conditions[ci].name},
                        {"plans", plans},
                        {"first_round_only", fallback},
                        {"invalid", invalid},
                        {"position_error", position_error},
                        {"sync_error", sync_error},
                        {"worst_limit_ratio", peer_worst}});
  }
  // The same ratios against the peer's recommended calls as they came, checks failed or not.
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    std::string line;
    for (std::size_t m : {std::size_t{2}, std::size_t{3}}) {
      double ratio = 0.0;
      int count = 0;
      for (const Row& r : rows)
        if (r.condition == ci && r.peer.ok && r.dyn[m].ok) {
          const double peer =
              r.peer.rejected_duration > 0.0 ? r.peer.rejected_duration : r.peer.duration;
          ratio += r.dyn[m].duration / peer;
          ++count;
        }
      line += (line.empty() ? "" : ", ") + std::string(kMethods[m].name) + " " +
              fmt("%.4f", ratio / std::max(count, 1));
      validity[ci]["ratio_to_unchecked_" + std::to_string(m)] = ratio / std::max(count, 1);
    }
    std::printf(
        "Mean duration / peer, %s, all sizes, against its recommended call's duration even "
        "where that failed its check: %s.\n",
        conditions[ci].name.c_str(), line.c_str());
  }
  doc["peer_validity"] = validity;
  int floor_runs = 0, floor_held = 0, floor_failed = 0;
  for (const auto* set : {&rows, &timing_rows})
    for (const Row& r : *set)
      for (std::size_t m = 0; m < kMethods.size(); ++m)
        if (kMethods[m].floor) {
          ++floor_runs;
          floor_failed += !r.dyn[m].ok;
          floor_held += r.dyn[m].ok && r.dyn[m].min_z >= kFloor - 1e-9;
        }
  std::printf(
      "dyntraj with the floor: %d of %d plans with lowest z ≥ %.1f m, %d without a "
      "trajectory.\n",
      floor_held, floor_runs, kFloor, floor_failed);
  doc["floor"] = {{"runs", floor_runs}, {"held", floor_held}, {"failed", floor_failed}};

  // Planning time at 30 waypoints.
  std::printf("\nPlanning time at 30 waypoints (%zu courses, median of %d calls each):\n\n",
              largest.size(), repetitions);
  std::printf("| limit | method | ms per plan | time / peer | duration / peer, mean |\n");
  std::printf("|---|---|---:|---:|---:|\n");
  Json timing = Json::array();
  for (std::size_t ci = 0; ci < conditions.size(); ++ci) {
    const std::string limit = conditions[ci].thrust ? "thrust ≤ 3.3 g" : "‖a‖ ≤ 32.36";
    double peer_ms = 0.0;
    int count = 0;
    for (const Row& r : timing_rows)
      if (r.condition == ci) peer_ms += r.peer.seconds * 1e3, ++count;
    std::printf("| %s | peer (pmm_uav_planner) | %.2f | 1.00 | 1.0000 |\n", limit.c_str(),
                peer_ms / count);
    for (std::size_t m = 0; m < kMethods.size(); ++m) {
      double ms = 0.0, ratio = 0.0;
      int ok = 0;
      for (const Row& r : timing_rows)
        if (r.condition == ci) {
          ms += r.dyn[m].seconds * 1e3;
          if (r.dyn[m].ok && r.peer.ok) ratio += r.dyn[m].duration / r.peer.duration, ++ok;
        }
      std::printf("| %s | %s | %.2f | %.2f | %.4f |\n", limit.c_str(), kMethods[m].name, ms / count,
                  ms / peer_ms, ratio / std::max(ok, 1));
      timing.push_back({{"condition", conditions[ci].name},
                        {"method", kMethods[m].name},
                        {"ms_per_plan", ms / count},
                        {"peer_ms_per_plan", peer_ms / count},
                        {"time_ratio", ms / peer_ms}});
    }
  }
  doc["timing_30_summary"] = timing;

  if (!output.empty()) {
    std::ofstream file(output);
    file << doc.dump(1) << '\n';
    if (!file) {
      std::fprintf(stderr, "pmm_courses: cannot write %s\n", output.c_str());
      return 1;
    }
  }
  return 0;
}

// ---- scenarios -------------------------------------------------------------------------------

Eigen::Vector3d point_of(const Json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

/// Start, the gate centres lap after lap, the finish (the start when not given): the shipped
/// scenario's course with every gate at its nominal centre.
int run_scenario(const std::string& path, int repetitions, bool header, double thrust_fraction) {
  std::ifstream file(path);
  if (!file) {
    std::fprintf(stderr, "pmm_courses: cannot read %s\n", path.c_str());
    return 1;
  }
  const Json doc = Json::parse(file);
  const Json& track = doc.at("track");
  const Eigen::Vector3d start = point_of(track.at("start").at("position"));
  const Eigen::Vector3d finish =
      track.contains("finish") ? point_of(track.at("finish").at("position")) : start;
  const int laps = track.value("laps", 3);
  const double thrust_to_weight =
      thrust_fraction * doc.at("vehicle").at("thrust_to_weight").get<double>();
  std::vector<Waypoint> w;
  const auto add = [&](const Eigen::Vector3d& p) {
    Waypoint x;
    x.id = static_cast<dyntraj::WaypointId>(w.size());
    x.position = p;
    w.push_back(x);
  };
  add(start);
  const std::size_t gates = track.at("gates").size();
  for (int lap = 0; lap < laps; ++lap)
    for (const Json& g : track.at("gates")) add(point_of(g.at("position")));
  add(finish);
  const Condition c = thrust_condition(thrust_to_weight);
  const std::string name = doc.value("name", path);

  if (header) {
    std::printf(
        "| scenario | gates × laps | thrust limit | planner | all laps + finish [s] | per lap [s] "
        "| finish leg [s] | max limit ratio | ms per plan | status |\n"
        "|---|---|---:|---|---:|---|---:|---:|---:|---|\n");
  }
  const auto print = [&](const char* planner, const Outcome& o) {
    if (!o.ok) {
      std::printf("| `%s` | %zu × %d | %.2f g | %s | | | | | | %s |\n", name.c_str(), gates, laps,
                  thrust_to_weight, planner, o.status.c_str());
      return;
    }
    // Lap k: from the previous lap's last gate (the start for the first) to this lap's last gate.
    std::string per_lap;
    double t = 0.0, lap_start = 0.0;
    std::size_t segment = 0;
    for (int lap = 0; lap < laps; ++lap) {
      for (std::size_t g = 0; g < gates; ++g) t += o.segment_times[segment++];
      per_lap += (lap ? ", " : "") + fmt("%.3f", t - lap_start);
      lap_start = t;
    }
    const std::string status =
        o.status +
        (o.rejected_duration > 0.0
             ? " (its second round's " + fmt("%.3f", o.rejected_duration) + " s fails its check)"
             : "");
    std::printf("| `%s` | %zu × %d | %.2f g | %s | %.3f | %s | %.3f | %.4f | %.2f | %s |\n",
                name.c_str(), gates, laps, thrust_to_weight, planner, o.duration, per_lap.c_str(),
                o.duration - t, std::max(o.worst, o.sampled_worst), o.seconds * 1e3,
                status.c_str());
  };
  print("peer (pmm_uav_planner)", run_peer(w, c, repetitions));
  print("dyntraj snap, α = 1", run_dyntraj(w, c, kMethods[2], repetitions));
  print("dyntraj jerk, α = 1", run_dyntraj(w, c, kMethods[3], repetitions));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int repetitions = 5, per_bucket = 10;
  double thrust_fraction = 1.0;
  std::string output;
  std::vector<std::string> scenarios;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "pmm_courses: %s needs a value\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--repetitions") {
      repetitions = std::max(1, std::atoi(value().c_str()));
    } else if (a == "--per-bucket") {
      per_bucket = std::max(1, std::atoi(value().c_str()));
    } else if (a == "--output") {
      output = value();
    } else if (a == "--scenario") {
      scenarios.push_back(value());
    } else if (a == "--thrust-fraction") {
      thrust_fraction = std::atof(value().c_str());
      if (!(thrust_fraction > 0.0 && thrust_fraction <= 1.0)) {
        std::fprintf(stderr, "pmm_courses: --thrust-fraction must be in (0, 1]\n");
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: pmm_courses [--repetitions N] [--per-bucket N] [--output FILE.json]\n"
                   "       pmm_courses --scenario FILE.json [--scenario FILE.json ...] "
                   "[--repetitions N] [--thrust-fraction F]\n");
      return 2;
    }
  }
  if (!scenarios.empty()) {
    for (std::size_t k = 0; k < scenarios.size(); ++k)
      if (run_scenario(scenarios[k], repetitions, k == 0, thrust_fraction) != 0) return 1;
    return 0;
  }
  return run_courses(repetitions, per_bucket, output);
}
