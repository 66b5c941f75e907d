// Position bounds in time allocation (time_allocation_box.hpp; method and measurements:
// docs/time-allocation.md, "Position bounds"). An axis that leaves the box is bent back by the
// smallest cost J over the free waypoint derivatives near the excursion such that the axis touches
// the bound tangentially (value at the bound, slope zero) at contact points; the exact extrema of
// the bent shape add contacts until none is left outside (an exchange method). Segment times are
// kept, so the heading is kept too; a shape that then exceeds another limit is stretched.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dyntraj/detail/hermite.hpp"
#include "dyntraj/detail/minimum_derivative_system.hpp"
#include "dyntraj/detail/real_roots.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "dyntraj/yaw.hpp"
#include "time_allocation_box.hpp"
#include "time_allocator.hpp"

namespace dyntraj::detail {
namespace {

constexpr int kRounds = 6;      ///< bend-then-stretch rounds (a stretch with fixed derivatives
                                ///< moves the path a little: bend again)
constexpr int kExchanges = 40;  ///< contact additions per axis and round
constexpr int kWindow = 2;      ///< waypoints either side of a bent segment whose derivatives move
constexpr double kMargin = 1e-6;  ///< contacts aim this far inside, × max(1, |bound|) [m]
constexpr double kMerge = 1e-4;   ///< a new contact this close (in u) to one moves it

double tolerance(double bound) { return kBoxTolerance * std::max(1.0, std::abs(bound)); }
double margin(double bound) { return kMargin * std::max(1.0, std::abs(bound)); }

/// Where one axis of one segment is held at the bound: normalised time u, the aimed value, and
/// +1 for a lower bound (x ≥ target), −1 for an upper one.
struct Contact {
  int segment;
  double u;
  double target;
  double sign;
};

/// The trajectory as segment times and waypoint derivatives (each segment the Hermite polynomial
/// of its end values), for bending one axis at a time.
template <int S>
class BoxShape {
 public:
  static constexpr int kCount = 2 * S;
  using Vector = Eigen::Matrix<double, kCount, 1>;
  using Row = Eigen::Matrix<double, 1, kCount>;

  BoxShape(std::span<const Waypoint> waypoints, const PiecewisePolynomial& p,
           const std::vector<char>& is_free)
      : waypoints_(waypoints), is_free_(is_free), T_(p.segment_durations()) {
    const int n = static_cast<int>(waypoints.size());
    D_.assign(n, Eigen::Matrix<double, S, 3>::Zero());
    movable_.assign(n, std::array<bool, S>{});
    for (int w = 0; w < n; ++w) {
      const int i = std::min(w, n - 2);
      const double tau = w < n - 1 ? 0.0 : T_[i];
      // A waypoint next to a fixed segment keeps its derivatives: the fixed segment is the
      // caller's.
      const bool next_to_fixed = (w > 0 && !is_free[w - 1]) || (w < n - 1 && !is_free[w]);
      for (int k = 1; k < S; ++k) {
        const Eigen::Vector3d* fixed = waypoints[w].fixed_derivative(k);
        for (int axis = 0; axis < 3; ++axis)
          D_[w](k, axis) = fixed != nullptr
                               ? (*fixed)[axis]
                               : horner(p.coefficients(i, axis), p.coefficient_count(), tau, k);
        movable_[w][k] = fixed == nullptr && !next_to_fixed;
        if (fixed != nullptr && !fixed->isZero(0.0)) homogeneous_ = false;
      }
    }
    for (char f : is_free)
      if (!f) homogeneous_ = false;
    for (double T : T_) mean_T_ += T / static_cast<double>(T_.size());
  }

  [[nodiscard]] bool homogeneous() const noexcept { return homogeneous_; }
  [[nodiscard]] int segments() const noexcept { return static_cast<int>(T_.size()); }

  /// Scaled end values z̃ of segment i on one axis (hermite.hpp).
  [[nodiscard]] Vector scaled(int i, int axis) const {
    Vector z;
    z(0) = 0.0;
    z(S) = waypoints_[i + 1].position[axis] - waypoints_[i].position[axis];
    double power = 1.0;
    for (int k = 1; k < S; ++k) {
      power *= T_[i];
      z(k) = power * D_[i](k, axis);
      z(S + k) = power * D_[i + 1](k, axis);
    }
    return z;
  }

  /// Coefficients in u of segment i on one axis, relative to its start waypoint.
  [[nodiscard]] Vector unit_coefficients(int i, int axis) const {
    return hermite_tables<S>().coefficient_map * scaled(i, axis);
  }

  /// The lowest (below) or highest point of segment i on one axis: {value, u}.
  [[nodiscard]] std::pair<double, double> extreme(int i, int axis, bool below) const {
    const Vector a = unit_coefficients(i, axis);
    const double base = waypoints_[i].position[axis];
    const auto value = [&](double u) {
      double r = 0.0;
      for (int j = kCount - 1; j >= 0; --j) r = r * u + a(j);
      return base + r;
    };
    std::pair<double, double> best{value(0.0), 0.0};
    const auto consider = [&](double u) {
      const double v = value(u);
      if (below ? v < best.first : v > best.first) best = {v, u};
    };
    consider(1.0);
    double slope[kCount], roots[kCount + 1];
    for (int j = 0; j + 1 < kCount; ++j) slope[j] = (j + 1) * a(j + 1);
    const int found = real_roots_in(slope, kCount - 1, 0.0, 1.0, roots);
    for (int r = 0; r < found; ++r) consider(roots[r]);
    return best;
  }

  /// Minimises the axis' J over the movable derivatives of the waypoints within kWindow of a
  /// contact's segment with the axis at each contact's target (sign·x ≥ sign·target, held with
  /// equality: the active set). Fills `multipliers` (one per contact; > 0: the contact pulls the
  /// wrong way and may be dropped). False when no derivative is movable or nothing finite solves.
  bool bend(int axis, const std::vector<Contact>& contacts, std::vector<double>& multipliers) {
    const int n = static_cast<int>(waypoints_.size());
    std::vector<char> near(n, 0);
    for (const Contact& c : contacts)
      for (int w = std::max(0, c.segment - kWindow); w <= std::min(n - 1, c.segment + 1 + kWindow);
           ++w)
        near[w] = 1;
    std::vector<std::array<int, S>> index(n);
    int m = 0;
    for (int w = 0; w < n; ++w)
      for (int k = 0; k < S; ++k) index[w][k] = (k > 0 && near[w] && movable_[w][k]) ? m++ : -1;
    if (m == 0) return false;
    const int q = static_cast<int>(contacts.size());
    // z̃ of segment i = B y + c with y the variables in units T̄^k·D (T̄: mean segment time).
    const auto affine = [&](int i, Eigen::Matrix<double, kCount, Eigen::Dynamic>& B, Vector& c) {
      B.setZero(kCount, m);
      c = scaled(i, axis);
      double power = 1.0;
      for (int k = 1; k < S; ++k) {
        power *= T_[i] / mean_T_;
        for (int end = 0; end < 2; ++end) {
          const int v = index[i + end][k];
          if (v < 0) continue;
          B(end * S + k, v) = power;
          c(end * S + k) = 0.0;
        }
      }
    };
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(m + q, m + q);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m + q);
    Eigen::Matrix<double, kCount, Eigen::Dynamic> B;
    Vector c;
    const auto& tables = hermite_tables<S>();
    for (int i = 0; i < segments(); ++i) {
      if (!near[i] && !near[i + 1]) continue;
      affine(i, B, c);
      const double weight = std::pow(T_[i] / mean_T_, 1 - 2 * S);
      K.topLeftCorner(m, m) += weight * B.transpose() * tables.cost * B;
      rhs.head(m) -= weight * B.transpose() * (tables.cost * c);
    }
    for (int r = 0; r < q; ++r) {
      const Contact& contact = contacts[r];
      affine(contact.segment, B, c);
      Row value_row;
      double power = 1.0;
      for (int j = 0; j < kCount; ++j, power *= contact.u) value_row(j) = power;  // u^j
      const Row value_map = value_row * tables.coefficient_map;
      K.block(m + r, 0, 1, m) = contact.sign * value_map * B;
      rhs(m + r) = contact.sign *
                   (contact.target - waypoints_[contact.segment].position[axis] - value_map.dot(c));
    }
    K.topRightCorner(m, q) = K.bottomLeftCorner(q, m).transpose();
    const Eigen::VectorXd y = K.partialPivLu().solve(rhs);
    if (!y.allFinite()) return false;
    for (int w = 0; w < n; ++w)
      for (int k = 1; k < S; ++k)
        if (index[w][k] >= 0) D_[w](k, axis) = y(index[w][k]) / std::pow(mean_T_, k);
    multipliers.assign(y.data() + m, y.data() + m + q);
    return true;
  }

  /// The free segments × k and their movable derivatives of order r ÷ k^r (the same path when
  /// homogeneous).
  void stretch(double k) {
    for (int i = 0; i < segments(); ++i)
      if (is_free_[i]) T_[i] *= k;
    for (std::size_t w = 0; w < D_.size(); ++w)
      for (int r = 1; r < S; ++r)
        if (waypoints_[w].fixed_derivative(r) == nullptr) D_[w].row(r) /= std::pow(k, r);
  }

  [[nodiscard]] PiecewisePolynomial trajectory() const {
    std::vector<double> coefficients(T_.size() * 3 * kCount);
    for (int i = 0; i < segments(); ++i)
      for (int axis = 0; axis < 3; ++axis) {
        const Vector a = unit_coefficients(i, axis);
        double* out = coefficients.data() + (static_cast<std::size_t>(i) * 3 + axis) * kCount;
        double inverse = 1.0;
        out[0] = waypoints_[i].position[axis];
        for (int j = 1; j < kCount; ++j) out[j] = a(j) * (inverse /= T_[i]);
      }
    return PiecewisePolynomial(T_, kCount, std::move(coefficients));
  }

  /// J = Σ T^{1−2s} z̃ᵀ Q z̃ over segments and axes.
  [[nodiscard]] double cost() const {
    double J = 0.0;
    for (int i = 0; i < segments(); ++i)
      for (int axis = 0; axis < 3; ++axis) {
        const Vector z = scaled(i, axis);
        J += std::max(0.0, z.dot(hermite_tables<S>().cost * z)) / std::pow(T_[i], 2 * S - 1);
      }
    return J;
  }

 private:
  std::span<const Waypoint> waypoints_;
  std::vector<char> is_free_;
  std::vector<double> T_;
  std::vector<Eigen::Matrix<double, S, 3>> D_;  ///< row k: derivative of order k (row 0 unused)
  std::vector<std::array<bool, S>> movable_;    ///< [w][k]: a variable of the bend
  bool homogeneous_ = true;
  double mean_T_ = 0.0;
};

/// True when every limit other than the box holds on the free segments (the vehicle limits to
/// 1 + 1e-12, the others, met before, to 1 + 1e-9).
bool within_limits(const PiecewisePolynomial& p, const std::vector<char>& is_free,
                   const DynamicLimits& limits) {
  constexpr double kAbove = 1.0 + 1e-9;
  const bool vehicle = limits.thrust_min || limits.thrust_max || limits.body_rate;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!is_free[i]) continue;
    const double from = p.segment_start(i), to = from + p.segment_duration(i);
    if (max_norm(p, 1, from, to).value > limits.velocity * kAbove ||
        max_norm(p, 2, from, to).value > limits.acceleration * kAbove ||
        (limits.jerk && max_norm(p, 3, from, to).value > *limits.jerk * kAbove))
      return false;
    if (limits.yaw_rate || limits.yaw_acceleration) {
      const YawMaxima y = yaw_maxima(p, from, to);
      if ((limits.yaw_rate && y.rate > *limits.yaw_rate * kAbove) ||
          (limits.yaw_acceleration && y.acceleration > *limits.yaw_acceleration * kAbove))
        return false;
    }
    if (vehicle && vehicle_limit_ratio(p, limits, from, to) > 1.0 + 1e-12) return false;
  }
  return true;
}

/// The farthest excursion of the free segments outside the box, beyond the tolerance.
BoxViolation free_violation(const PiecewisePolynomial& p, const std::vector<char>& is_free,
                            const DynamicLimits& limits) {
  BoxViolation worst;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!is_free[i]) continue;
    const double from = p.segment_start(i);
    const BoxViolation v = box_violation(p, limits, from, from + p.segment_duration(i));
    if (v.axis < 0) continue;
    const double bound = v.below ? *limits.position_min[v.axis] : *limits.position_max[v.axis];
    if (v.distance > tolerance(bound) && v.distance > worst.distance) worst = v;
  }
  return worst;
}

/// The active-set exchange on one axis: add the farthest point outside on each free segment
/// (moving a contact of that segment within kMerge instead of adding one beside it), drop contacts
/// whose multiplier says they pull the wrong way, until the exact extrema are all inside. Returns
/// the contacts used (0: the axis was inside or unbounded), or −1 with the reason in `why`
/// (`excursion` describes what was outside).
template <int S>
int bend_axis(BoxShape<S>& shape, int axis, const DynamicLimits& limits,
              const std::vector<char>& is_free, const std::string& excursion, std::string& why) {
  const auto& low = limits.position_min[axis];
  const auto& high = limits.position_max[axis];
  if (!low && !high) return 0;
  std::vector<Contact> contacts;
  std::vector<double> multipliers;
  for (int exchange = 0;; ++exchange) {
    bool added = false;
    for (int i = 0; i < shape.segments(); ++i) {
      if (!is_free[i]) continue;
      for (const double sign : {1.0, -1.0}) {
        const auto& bound = sign > 0.0 ? low : high;
        if (!bound) continue;
        // Not a structured binding: clang 14 cannot capture one in the lambda below.
        const std::pair<double, double> extreme = shape.extreme(i, axis, sign > 0.0);
        const double value = extreme.first, u = extreme.second;
        if (!(sign * (*bound - value) > tolerance(*bound))) continue;
        const Contact contact{i, u, *bound + sign * margin(*bound), sign};
        const auto close = std::find_if(contacts.begin(), contacts.end(), [&](const Contact& c) {
          return c.segment == i && c.sign == sign && std::abs(c.u - u) < kMerge;
        });
        if (close != contacts.end())
          *close = contact;
        else
          contacts.push_back(contact);
        added = true;
      }
    }
    if (!added) return static_cast<int>(contacts.size());
    if (exchange >= kExchanges) {
      const PiecewisePolynomial bent = shape.trajectory();
      why = "bending the trajectory inside the position box did not converge (" +
            describe(free_violation(bent, is_free, limits), limits, bent) + ")";
      return -1;
    }
    for (int drop = 0;; ++drop) {
      if (!shape.bend(axis, contacts, multipliers)) {
        why = "the trajectory leaves the position box (" + excursion +
              ") and no free waypoint derivative near it can bend it back";
        return -1;
      }
      const auto worst = std::max_element(multipliers.begin(), multipliers.end());
      if (contacts.size() <= 1 || drop > 8 || !(*worst > 0.0)) break;
      contacts.erase(contacts.begin() + (worst - multipliers.begin()));
    }
  }
}

template <int S>
void keep_inside(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                 const TimeAllocationOptions& options, const std::vector<char>& is_free) {
  const DynamicLimits& limits = options.limits;
  const bool with_yaw = gives_yaw(waypoints);
  const YawPlanningOptions yaw{options.yaw_minimize, options.rest_to_rest};
  PiecewisePolynomial p = result.trajectory;
  const auto fail = [&](std::string why) {
    result = TimeAllocationResult{};
    result.status = AllocationStatus::infeasible;
    result.message = std::move(why);
  };
  int contacts_used = 0;
  double stretched = 1.0;
  for (int round = 0;; ++round) {
    const BoxViolation first = free_violation(p, is_free, limits);
    if (first.axis < 0) break;
    if (round >= kRounds)
      return fail("no shape within the position box meets the other limits too (" +
                  describe(first, limits, p) + ")");
    BoxShape<S> shape(waypoints, p, is_free);
    const std::string excursion = describe(first, limits, p);
    for (int axis = 0; axis < 3; ++axis) {
      std::string why;
      const int used = bend_axis(shape, axis, limits, is_free, excursion, why);
      if (used < 0) return fail(std::move(why));
      contacts_used += used;
    }
    PiecewisePolynomial bent = shape.trajectory();
    if (p.has_yaw()) bent = bent.with_yaw(p.yaw_coefficient_count(), p.yaw_coefficients());
    if (!accuracy_problem<S>(bent,
                             [&] {
                               std::vector<Eigen::Vector3d> positions;
                               for (const Waypoint& w : waypoints) positions.push_back(w.position);
                               return positions;
                             }())
             .empty())
      return fail(
          "the shape bent inside the position box is not representable to the accuracy "
          "tolerances (docs/accuracy.md)");
    if (within_limits(bent, is_free, limits)) {
      p = std::move(bent);
      continue;  // re-checked by the loop head (it is inside: the loop ends)
    }
    // The bent shape exceeds another limit: stretch the free segments. When homogeneous the path,
    // and so the box, is kept exactly; otherwise bend again at the new times.
    const auto candidate = [&](double k) {
      if (shape.homogeneous()) return scale_time(bent, k);
      BoxShape<S> copy = shape;
      copy.stretch(k);
      PiecewisePolynomial q = copy.trajectory();
      return with_yaw ? plan_yaw(q, waypoints, yaw) : q;
    };
    double infeasible_k = 1.0, feasible_k = 1.0;
    PiecewisePolynomial best;
    for (int grow = 0;; ++grow) {
      if (grow >= 40 || !(feasible_k < 1e3))
        return fail("no stretch of the shape bent inside the position box meets the other limits");
      infeasible_k = feasible_k;
      feasible_k *= 1.25;
      best = candidate(feasible_k);
      if (within_limits(best, is_free, limits)) break;
    }
    while (feasible_k - infeasible_k > 1e-4 * feasible_k) {
      const double k = 0.5 * (feasible_k + infeasible_k);
      PiecewisePolynomial c = candidate(k);
      if (within_limits(c, is_free, limits)) {
        feasible_k = k;
        best = std::move(c);
      } else {
        infeasible_k = k;
      }
    }
    stretched *= feasible_k;
    p = std::move(best);
  }
  if (contacts_used == 0) return;  // inside as it was
  result.trajectory = std::move(p);
  result.segment_times = result.trajectory.segment_durations();
  result.duration = result.trajectory.duration();
  result.cost = BoxShape<S>(waypoints, result.trajectory, is_free).cost();
  result.time_scale *= stretched;
  report_maxima(result, is_free);
  const YawMaxima y = yaw_maxima(result.trajectory);
  result.max_yaw_rate = y.rate;
  result.max_yaw_acceleration = y.acceleration;
  report_vehicle_maxima(result, limits);
  result.message +=
      "; bent inside the position box (" + std::to_string(contacts_used) + " contact points" +
      (stretched > 1.0 ? ", free segments then stretched " + std::to_string(stretched) + "x"
                       : std::string()) +
      ")";
}

}  // namespace

void keep_inside_box(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                     const TimeAllocationOptions& options) {
  if (!result.ok()) return;
  if (has_position_bounds(options.limits) && !result.segment_times.empty()) {
    const std::size_t n = result.segment_times.size();
    std::vector<char> is_free(n, 1);
    for (std::size_t i = 0; i < options.fixed_segment_times.size() && i < n; ++i)
      is_free[i] = !(options.fixed_segment_times[i] > 0.0);
    switch (options.minimize) {
      case Minimize::acceleration:
        keep_inside<2>(result, waypoints, options, is_free);
        break;
      case Minimize::jerk:
        keep_inside<3>(result, waypoints, options, is_free);
        break;
      case Minimize::snap:
        keep_inside<4>(result, waypoints, options, is_free);
        break;
    }
    if (!result.ok()) return;
  }
  const PositionExtent extent = position_extent(result.trajectory);
  result.min_position = extent.min;
  result.max_position = extent.max;
}

std::string waypoint_outside_box(std::span<const Waypoint> waypoints,
                                 const TimeAllocationOptions& options) {
  if (!has_position_bounds(options.limits)) return {};
  const auto free = [&](std::size_t segment) {
    return options.fixed_segment_times.empty() || !(options.fixed_segment_times[segment] > 0.0);
  };
  for (std::size_t w = 0; w < waypoints.size(); ++w) {
    if (!(w > 0 && free(w - 1)) && !(w + 1 < waypoints.size() && free(w))) continue;
    const std::string problem = point_outside_box(
        waypoints[w].position, options.limits,
        "waypoints[" + std::to_string(w) + "] (id " + std::to_string(waypoints[w].id) + ")");
    if (!problem.empty()) return problem;
  }
  return {};
}

}  // namespace dyntraj::detail
