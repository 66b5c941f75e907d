/// `dyntraj solve [FILE|-]`: parses a waypoint problem, solves it with the minimum-derivative
/// solver and prints the trajectory, its summary figures and the requested samples as one JSON
/// object.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "commands.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/state.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "dyntraj/waypoint.hpp"
#include "dyntraj/yaw.hpp"
#include "json_input.hpp"

namespace dyntraj::cli {

namespace {

using OrderedJson = nlohmann::ordered_json;

/// Slack of the dt rule and of sample times at the ends of the trajectory [s] (docs/cli.md).
constexpr double kTimeTolerance = 1e-9;

/// The input domain is the library's (input_domain.hpp); segment times have a floor here too:
/// without it the fuzzer found answers with null (NaN) maxima for a segment time of 1e-300.
constexpr double kMinSegmentTime = 1e-3;  ///< [s]

/// A finite number in [low, high]; the message names the field and the range.
double number_in(const JsonField& field, double low, double high) {
  const double x = field.number();
  if (!(x >= low && x <= high))
    field.fail("must be within [" + format_bound(low) + ", " + format_bound(high) + "], got " +
               describe(field.value()));
  return x;
}

/// Three coordinates, each within ±kMaxMagnitude.
Eigen::Vector3d coordinates(const JsonField& field) {
  Eigen::Vector3d v = field.vector3();
  for (int k = 0; k < 3; ++k) v[k] = number_in(field.element(k), -kMaxMagnitude, kMaxMagnitude);
  return v;
}

using Limits = DynamicLimits;

/// K evenly spaced local times per segment, both ends included.
struct PerSegmentSamples {
  std::int64_t count = 0;
};
/// Global times k·dt while k·dt ≤ duration + 1e-9, plus the end time.
struct PeriodicSamples {
  double dt = 0.0;  ///< [s]
};
/// Exactly these global times, in this order.
struct ListedSamples {
  std::vector<double> times;  ///< [s]
};
using SampleSpec = std::variant<std::monostate, PerSegmentSamples, PeriodicSamples, ListedSamples>;

struct SolveRequest {
  Minimize minimize = Minimize::snap;
  Minimize yaw_minimize = Minimize::jerk;
  std::vector<Waypoint> waypoints;
  std::optional<std::vector<double>> segment_times;  ///< [s]; absent: allocate from limits
  std::optional<Limits> limits;
  double aggressiveness = 0.0;  ///< TimeAllocationOptions::aggressiveness (allocated times only)
  SampleSpec samples;
};

// ---- parsing ---------------------------------------------------------------------------------

Waypoint parse_waypoint(const JsonField& field, std::size_t index) {
  field.expect_object({"id", "position", "velocity", "acceleration", "jerk", "yaw", "yaw_rate"});
  Waypoint w;
  w.id = static_cast<WaypointId>(index);  // default id: the index in the list
  if (auto id = field.find("id")) w.id = id->integer();
  w.position = coordinates(field.at("position"));
  if (auto v = field.find("velocity")) w.velocity = coordinates(*v);
  if (auto a = field.find("acceleration")) w.acceleration = coordinates(*a);
  if (auto j = field.find("jerk")) w.jerk = coordinates(*j);
  if (auto yaw = field.find("yaw")) w.yaw = number_in(*yaw, -kMaxMagnitude, kMaxMagnitude);
  if (auto rate = field.find("yaw_rate")) {
    if (!w.yaw) rate->fail("needs a yaw at the same waypoint");
    w.yaw_rate = number_in(*rate, -kMaxMagnitude, kMaxMagnitude);
  }
  return w;
}

Limits parse_limits(const JsonField& field) {
  field.expect_object({"velocity", "acceleration", "jerk", "yaw_rate", "yaw_acceleration",
                       "thrust_min", "thrust_max", "body_rate", "gravity", "position_min",
                       "position_max"});
  Limits limits;
  limits.velocity = number_in(field.at("velocity"), kMinLimit, kMaxMagnitude);
  limits.acceleration = number_in(field.at("acceleration"), kMinLimit, kMaxMagnitude);
  if (auto jerk = field.find("jerk")) limits.jerk = number_in(*jerk, kMinLimit, kMaxMagnitude);
  if (auto rate = field.find("yaw_rate"))
    limits.yaw_rate = number_in(*rate, kMinLimit, kMaxMagnitude);
  if (auto acceleration = field.find("yaw_acceleration"))
    limits.yaw_acceleration = number_in(*acceleration, kMinLimit, kMaxMagnitude);
  // The vehicle limits' relation to gravity (f_min < g < f_max) is checked by allocate_times.
  if (auto g = field.find("gravity")) limits.gravity = number_in(*g, kMinLimit, kMaxMagnitude);
  if (auto f = field.find("thrust_min")) limits.thrust_min = number_in(*f, 0.0, kMaxMagnitude);
  if (auto f = field.find("thrust_max"))
    limits.thrust_max = number_in(*f, kMinLimit, kMaxMagnitude);
  if (auto rate = field.find("body_rate"))
    limits.body_rate = number_in(*rate, kMinLimit, kMaxMagnitude);
  // min < max per axis is checked by allocate_times, naming limits.position_min[k].
  if (auto low = field.find("position_min")) limits.position_min = low->optional_vector3();
  if (auto high = field.find("position_max")) limits.position_max = high->optional_vector3();
  return limits;
}

SampleSpec parse_samples(const JsonField& field, std::int64_t max_samples) {
  field.expect_object({"per_segment", "dt", "times"});
  if (field.value().size() != 1)
    field.fail("must have exactly one of per_segment, dt, times, got " +
               std::to_string(field.value().size()));
  if (auto k = field.find("per_segment")) {
    const std::int64_t count = k->integer();
    if (count < 2)
      k->fail("must be >= 2 (both ends of each segment), got " + std::to_string(count));
    if (count > max_samples)
      k->fail("is absurdly large (more than " + std::to_string(max_samples) + " samples)");
    return PerSegmentSamples{count};
  }
  if (auto dt = field.find("dt")) return PeriodicSamples{dt->positive_number()};
  const JsonField times = field.at("times");
  if (static_cast<std::int64_t>(times.array_size()) > max_samples)
    times.fail("is absurdly long (more than " + std::to_string(max_samples) + " samples)");
  return ListedSamples{times.numbers()};
}

SolveRequest parse_solve_request(const Json& document, const SolveBounds& bounds) {
  const JsonField root(document, "");
  root.expect_object({"minimize", "yaw_minimize", "waypoints", "segment_times", "limits",
                      "aggressiveness", "samples"});
  SolveRequest request;
  const auto derivative = [](const JsonField& field) {
    const auto m = minimize_from_string(field.string());
    if (!m)
      field.fail("must be \"acceleration\", \"jerk\" or \"snap\", got " + describe(field.value()));
    return *m;
  };
  if (auto minimize = root.find("minimize")) request.minimize = derivative(*minimize);
  if (auto minimize = root.find("yaw_minimize")) request.yaw_minimize = derivative(*minimize);
  const JsonField waypoints = root.at("waypoints");
  const std::size_t n = waypoints.array_size();
  request.waypoints.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    request.waypoints.push_back(parse_waypoint(waypoints.element(i), i));
  if (auto times = root.find("segment_times")) {
    request.segment_times.emplace(times->array_size());
    for (std::size_t i = 0; i < request.segment_times->size(); ++i)
      (*request.segment_times)[i] = number_in(times->element(i), kMinSegmentTime, kMaxMagnitude);
  }
  if (auto limits = root.find("limits")) {
    request.limits = parse_limits(*limits);
    if (request.segment_times)
      limits->fail(
          "applies to allocated times only: give segment_times to fix the times, or limits to "
          "allocate them within the limits, not both");
  }
  if (!request.segment_times && !request.limits)
    throw InvalidInput(
        "segment_times is required when limits is not given (give segment_times, or "
        "limits to allocate the times)");
  if (auto aggressiveness = root.find("aggressiveness")) {
    if (request.segment_times)
      aggressiveness->fail("applies to allocated times only (give limits without segment_times)");
    request.aggressiveness = number_in(*aggressiveness, 0.0, 1.0);
  }
  if (auto samples = root.find("samples"))
    request.samples = parse_samples(*samples, bounds.max_samples);
  return request;
}

// ---- solving ---------------------------------------------------------------------------------

struct Solution {
  std::vector<double> segment_times;  ///< the times used, exactly as given or allocated [s]
  PiecewisePolynomial trajectory;
  double cost = 0.0;  ///< J of the trajectory
  /// The allocation's outcome (AllocationStatus as text), "fixed" for given segment times.
  std::string allocation_status = "fixed";
  std::string allocation_message = "segment_times given";
  int evaluations = 0;  ///< the allocator's objective evaluations
};

/// The path without segment_times: allocate them from the limits. Ends stay as the input gives
/// them (the contract: anything not given is free, at the ends too), so rest_to_rest is off.
Solution solve_with_time_allocation(const SolveRequest& request) {
  TimeAllocationOptions options;
  options.limits = *request.limits;
  options.minimize = request.minimize;
  options.yaw_minimize = request.yaw_minimize;
  options.rest_to_rest = false;
  options.aggressiveness = request.aggressiveness;
  TimeAllocationResult result = allocate_times(request.waypoints, options);
  if (!result.ok()) throw InvalidInput("limits: " + result.message);
  return {std::move(result.segment_times),
          std::move(result.trajectory),
          result.cost,
          std::string(to_string(result.status)),
          result.message,
          result.evaluations};
}

Solution solve(const SolveRequest& request) {
  if (!request.segment_times) return solve_with_time_allocation(request);
  MinimumDerivativeResult result =
      solve_minimum_derivative(request.waypoints, *request.segment_times, request.minimize);
  return {*request.segment_times,
          plan_yaw(result.trajectory, request.waypoints, {request.yaw_minimize, false}),
          result.cost};
}

/// State on segment `segment` at local time τ. Samples at a segment's end use that segment's own
/// polynomial, so a sample's values always belong to the segment it is tagged with.
State evaluate_on_segment(const PiecewisePolynomial& trajectory, int segment, double tau) {
  return trajectory.evaluate_segment(segment, tau);  // position … snap and the heading
}

struct Extrema {
  double max_speed = 0.0;         ///< [m/s]
  double max_acceleration = 0.0;  ///< [m/s²]
};

/// Exact maxima (real roots of d/dt‖·‖², feasibility.hpp).
Extrema exact_extrema(const PiecewisePolynomial& trajectory) {
  return {max_norm(trajectory, 1).value, max_norm(trajectory, 2).value};
}

// ---- sampling --------------------------------------------------------------------------------

struct SamplePoint {
  double t = 0.0;    ///< reported global time [s]
  int segment = 0;   ///< segment the sample is tagged with
  double tau = 0.0;  ///< local time on that segment, inside [0, T_segment] [s]
};

/// Tags a global time in [0, duration] (up to the tolerance) with its segment and local time.
SamplePoint locate(const PiecewisePolynomial& trajectory, double t) {
  const double clamped = std::clamp(t, 0.0, trajectory.duration());
  const int i = trajectory.segment_index(clamped);
  const double tau =
      std::clamp(clamped - trajectory.segment_start(i), 0.0, trajectory.segment_duration(i));
  return {t, i, tau};
}

std::vector<SamplePoint> plan_samples(const SampleSpec& spec, const PiecewisePolynomial& trajectory,
                                      std::int64_t max_samples) {
  std::vector<SamplePoint> points;
  const double duration = trajectory.duration();
  const int segments = trajectory.segment_count();
  if (const auto* per = std::get_if<PerSegmentSamples>(&spec)) {
    if (per->count > max_samples / segments)
      throw InvalidInput("samples.per_segment: " + std::to_string(per->count) + " on " +
                         std::to_string(segments) + " segments is more than " +
                         std::to_string(max_samples) + " samples");
    points.reserve(per->count * segments);
    for (int i = 0; i < segments; ++i) {
      const double T = trajectory.segment_duration(i);
      for (std::int64_t k = 0; k < per->count; ++k) {
        // The last local time is exactly T, not T·(K−1)/(K−1) with rounding.
        const double tau = k + 1 == per->count ? T : T * static_cast<double>(k) / (per->count - 1);
        points.push_back({trajectory.segment_start(i) + tau, i, tau});
      }
    }
  } else if (const auto* periodic = std::get_if<PeriodicSamples>(&spec)) {
    const double count = std::floor((duration + kTimeTolerance) / periodic->dt) + 1.0;
    if (!(count + 1.0 <= static_cast<double>(max_samples)))
      throw InvalidInput("samples.dt: " + describe(periodic->dt) + " on a " + describe(duration) +
                         " s trajectory is more than " + std::to_string(max_samples) + " samples");
    const auto n = static_cast<std::int64_t>(count);
    points.reserve(n + 1);
    for (std::int64_t k = 0; k < n; ++k) points.push_back(locate(trajectory, k * periodic->dt));
    if (duration - points.back().t > kTimeTolerance) points.push_back(locate(trajectory, duration));
  } else if (const auto* listed = std::get_if<ListedSamples>(&spec)) {
    points.reserve(listed->times.size());
    for (std::size_t k = 0; k < listed->times.size(); ++k) {
      const double t = listed->times[k];
      if (t < -kTimeTolerance || t > duration + kTimeTolerance)
        throw InvalidInput("samples.times[" + std::to_string(k) +
                           "] must be within [0, duration = " + describe(duration) + "], got " +
                           describe(t));
      points.push_back(locate(trajectory, t));
    }
  }
  return points;
}

// ---- output ----------------------------------------------------------------------------------

OrderedJson to_json(const Eigen::Vector3d& v) { return OrderedJson::array({v[0], v[1], v[2]}); }

OrderedJson coefficients_json(const PiecewisePolynomial& trajectory) {
  OrderedJson segments = OrderedJson::array();
  for (int i = 0; i < trajectory.segment_count(); ++i) {
    OrderedJson axes = OrderedJson::array();
    for (int axis = 0; axis < 3; ++axis) {
      const double* c = trajectory.coefficients(i, axis);
      axes.push_back(std::vector<double>(c, c + trajectory.coefficient_count()));
    }
    segments.push_back(std::move(axes));
  }
  return segments;
}

/// ψ's coefficients per segment (ascending powers of τ); empty without a heading.
OrderedJson yaw_coefficients_json(const PiecewisePolynomial& trajectory) {
  OrderedJson segments = OrderedJson::array();
  if (!trajectory.has_yaw()) return segments;
  for (int i = 0; i < trajectory.segment_count(); ++i) {
    const double* c = trajectory.yaw_coefficients(i);
    segments.push_back(std::vector<double>(c, c + trajectory.yaw_coefficient_count()));
  }
  return segments;
}

/// Samples are streamed one by one: a large request should not build a DOM of gigabytes.
void write_samples(std::ostream& out, const PiecewisePolynomial& trajectory,
                   const std::vector<SamplePoint>& points) {
  out << '[';
  for (std::size_t k = 0; k < points.size(); ++k) {
    const SamplePoint& p = points[k];
    const State s = evaluate_on_segment(trajectory, p.segment, p.tau);
    OrderedJson sample;
    sample["t"] = p.t;
    sample["segment"] = p.segment;
    sample["position"] = to_json(s.position);
    sample["velocity"] = to_json(s.velocity);
    sample["acceleration"] = to_json(s.acceleration);
    sample["jerk"] = to_json(s.jerk);
    sample["snap"] = to_json(s.snap);
    sample["yaw"] = s.yaw;
    sample["yaw_rate"] = s.yaw_rate;
    sample["yaw_acceleration"] = s.yaw_acceleration;
    out << (k == 0 ? "" : ",") << sample.dump();
  }
  out << ']';
}

/// The answer promises finite numbers only (a NaN would be printed as null). Inside the input
/// domain the solver keeps that promise; this is the last line of defence, checked before anything
/// is written: one extra evaluation per sample, cheap beside printing it.
void expect_finite(const Solution& solution, const Extrema& extrema,
                   const std::vector<SamplePoint>& points) {
  const auto fail = [](const std::string& what) {
    throw InvalidInput("input: the solution is not finite (" + what +
                       "); the problem is too ill-conditioned for double precision");
  };
  for (std::size_t i = 0; i < solution.segment_times.size(); ++i)
    if (!std::isfinite(solution.segment_times[i])) fail("segment_times[" + std::to_string(i) + "]");
  if (!std::isfinite(solution.trajectory.duration())) fail("duration");
  if (!std::isfinite(solution.cost)) fail("cost");
  if (!std::isfinite(extrema.max_speed)) fail("max_speed");
  if (!std::isfinite(extrema.max_acceleration)) fail("max_acceleration");
  for (std::size_t k = 0; k < points.size(); ++k) {
    const State s = evaluate_on_segment(solution.trajectory, points[k].segment, points[k].tau);
    for (int order = 0; order <= 4; ++order)
      if (!s.derivative(order).allFinite()) fail("samples[" + std::to_string(k) + "]");
    if (!std::isfinite(s.yaw) || !std::isfinite(s.yaw_rate) || !std::isfinite(s.yaw_acceleration))
      fail("samples[" + std::to_string(k) + "] yaw");
  }
}

/// Parses, solves and answers one problem; shared by run_solve (FILE or stdin) and
/// solve_json_text (a buffer: the fuzz target).
int solve_document(const Json& document, std::ostream& out, const SolveBounds& bounds) {
  const SolveRequest request = parse_solve_request(document, bounds);

  const auto start = std::chrono::steady_clock::now();
  const Solution solution = solve(request);
  const auto stop = std::chrono::steady_clock::now();

  const PiecewisePolynomial& trajectory = solution.trajectory;
  const std::vector<SamplePoint> points =
      plan_samples(request.samples, trajectory, bounds.max_samples);
  const Extrema extrema = exact_extrema(trajectory);
  expect_finite(solution, extrema, points);

  OrderedJson head;
  // "ok" for fixed times and for an allocation the optimiser finished or stopped at its budget;
  // "suboptimal" when it gave up: the trajectory keeps the limits but may be slower than needed.
  head["status"] = solution.allocation_status == to_string(AllocationStatus::optimizer_failed)
                       ? "suboptimal"
                       : "ok";
  head["allocation_status"] = solution.allocation_status;
  head["allocation_message"] = solution.allocation_message;
  head["evaluations"] = solution.evaluations;
  head["segment_times"] = solution.segment_times;
  head["duration"] = trajectory.duration();
  head["cost"] = solution.cost;
  head["max_speed"] = extrema.max_speed;
  head["max_acceleration"] = extrema.max_acceleration;
  const YawMaxima yaw = yaw_maxima(trajectory);
  head["max_yaw_rate"] = yaw.rate;
  head["max_yaw_acceleration"] = yaw.acceleration;
  const double gravity = request.limits ? request.limits->gravity : DynamicLimits{}.gravity;
  const ThrustRange thrust = thrust_range(trajectory, gravity);
  head["min_thrust"] = thrust.min;
  head["max_thrust"] = thrust.max;
  const double body_rate = body_rate_bound(trajectory, gravity).upper;
  if (std::isfinite(body_rate))
    head["max_body_rate"] = body_rate;
  else
    head["max_body_rate"] = nullptr;  // thrust not upward somewhere: no bound
  const PositionExtent extent = position_extent(trajectory);
  head["min_position"] = {extent.min.x(), extent.min.y(), extent.min.z()};
  head["max_position"] = {extent.max.x(), extent.max.y(), extent.max.z()};
  head["coefficients"] = coefficients_json(trajectory);
  head["yaw_coefficients"] = yaw_coefficients_json(trajectory);
  head["samples"] = nullptr;  // placeholder: streamed below, in its place in the key order
  head["solve_time_us"] = std::chrono::duration<double, std::micro>(stop - start).count();

  // Everything that can fail has run: from here on only output is written.
  out << '{';
  bool first = true;
  for (const auto& [key, value] : head.items()) {
    out << (first ? "" : ",") << OrderedJson(key).dump() << ':';
    first = false;
    if (key == "samples")
      write_samples(out, trajectory, points);
    else
      out << value.dump();
  }
  out << "}\n";
  return 0;
}

}  // namespace

int run_solve(std::span<const std::string_view> args, std::ostream& out) {
  const std::optional<std::string_view> source = input_argument(
      args, "usage: dyntraj solve [FILE|-]",
      "reads a waypoint problem as JSON (FILE, or stdin for - or none) and prints the "
      "minimum-derivative trajectory as JSON; every key: docs/cli.md",
      out);
  if (!source) return 0;
  return solve_document(read_json_input(*source), out, SolveBounds{});
}

int solve_json_text(std::string_view json_text, std::ostream& out, const SolveBounds& bounds) {
  return solve_document(parse_json_text(json_text), out, bounds);
}

}  // namespace dyntraj::cli
