// The time allocator's objective and guess scaling: the limit penalty on samples of each segment.

#include <algorithm>
#include <cmath>

#include "hermite_samples.hpp"
#include "time_allocator.hpp"

namespace dyntraj::detail {

namespace {

/// Penalty samples per segment, at u = k/(K−1): both ends included, because the peak speed of a
/// fast pass often sits at a waypoint.
constexpr int kSamples = 12;
/// Weight of the limit penalty relative to the (normalised) objective.
constexpr double kPenaltyWeight = 1e4;

template <int S>
using SampleWeights = HermiteSampleRows<S, kSamples>;

/// φ(x) = x² for x > 0: a C¹ one-sided penalty on x = ‖d‖²/limit² − 1.
inline double penalty(double x) { return x > 0.0 ? x * x : 0.0; }
inline double penalty_slope(double x) { return x > 0.0 ? 2.0 * x : 0.0; }

}  // namespace

template <int S>
void Allocator<S>::scale_to_limits() {
  for (int iteration = 0; iteration < (homogeneous_ ? 1 : 3); ++iteration) {
    system_.solve(T_);
    const double needed = sampled_limit_ratio();
    if (!std::isfinite(needed) || needed <= 0.0 || (!homogeneous_ && std::abs(needed - 1.0) < 1e-3))
      break;
    for (int i : free_) T_[i] *= needed;
  }
}

template <int S>
double Allocator<S>::sampled_limit_ratio() const {
  const SampleWeights<S>& weights = SampleWeights<S>::get();
  double worst = 0.0;
  for (int i : free_) {
    double power[S];
    const EndValues scaled = scaled_end_values(i, power);
    double inverse_T_r = 1.0;
    for (int r = 1; r <= (limit_[3] > 0.0 ? 3 : 2); ++r) {
      inverse_T_r /= T_[i];
      const Eigen::Matrix<double, kSamples, 3> d = weights.at[r].lazyProduct(scaled);
      const double peak = std::sqrt(d.rowwise().squaredNorm().maxCoeff()) * inverse_T_r;
      worst = std::max(worst, std::pow(peak / limit_[r], 1.0 / r));
    }
  }
  return worst;
}

template <int S>
double Allocator<S>::evaluate(bool with_gradient) {
  const SampleWeights<S>& weights = SampleWeights<S>::get();
  const auto& cost_matrix = hermite_tables<S>().cost;
  const int n = system_.waypoint_count();
  const int top_order = limit_[3] > 0.0 ? 3 : 2;
  double cost = 0.0, total = 0.0;
  if (with_gradient) {
    gradient_.assign(n - 1, 0.0);
    adjoint_.assign(n, System::Rhs::Zero());
    cost_products_.resize(n - 1);
  }
  bool any = false;
  for (int i = 0; i + 1 < n; ++i) {
    const double T = T_[i];
    double power[S];  // T^k
    const EndValues scaled = scaled_end_values(i, power);
    const EndValues y = cost_matrix * scaled;
    if (with_gradient) cost_products_[i] = y;  // the implicit part below needs Q z̃ again
    double energy = 0.0, weighted = 0.0;       // z̃ᵀy, z̃ᵀK y
    for (int l = 0; l < kCount; ++l) {
      const double e = scaled.row(l).dot(y.row(l));
      energy += e;
      weighted += (l % S) * e;
    }
    double inverse_power = 1.0 / T;  // T^{1−2s}
    for (int e = 1; e < 2 * S - 1; ++e) inverse_power /= T;
    cost += inverse_power * energy;
    if (!is_free_[i]) continue;  // limits and slopes only where times move
    if (with_gradient)
      gradient_[i] = inverse_power / T * ((1 - 2 * S) * energy + 2.0 * weighted) / cost_scale_ +
                     time_weight_ / time_scale_;
    EndValues dz = EndValues::Zero();  // ∂P/∂z
    double explicit_slope = 0.0;
    double inverse_T_r = 1.0;  // T^{−r}
    bool segment_violated = false;
    for (int r = 1; r <= top_order; ++r) {
      inverse_T_r /= T;
      const double inverse_limit_squared = 1.0 / (penalty_limit_[r] * penalty_limit_[r]);
      const Eigen::Matrix<double, kSamples, 3> d = inverse_T_r * weights.at[r].lazyProduct(scaled);
      const Eigen::Matrix<double, kSamples, 1> x =
          d.rowwise().squaredNorm() * inverse_limit_squared -
          Eigen::Matrix<double, kSamples, 1>::Ones();
      if (!(x.maxCoeff() > 0.0)) continue;  // the common case: every sample within the limit
      Eigen::Matrix<double, kSamples, 3> slope;
      for (int k = 0; k < kSamples; ++k) {
        if (x[k] > 0.0) {
          total += penalty(x[k]);
          slope.row(k) = penalty_slope(x[k]) * 2.0 * inverse_limit_squared * d.row(k);
        } else {
          slope.row(k).setZero();
        }
      }
      if (!with_gradient) continue;
      segment_violated = any = true;
      const EndValues g = inverse_T_r * weights.at[r].transpose().lazyProduct(slope);  // ∂P/∂z̃
      for (int l = 0; l < kCount; ++l) {
        dz.row(l) += g.row(l) * power[l % S];
        explicit_slope += (l % S - r) * g.row(l).dot(scaled.row(l)) / T;
      }
    }
    if (!segment_violated) continue;
    gradient_[i] += kPenaltyWeight * explicit_slope;
    for (int k = 1; k < S; ++k) {
      if (!system_.is_fixed(i, k)) adjoint_[i].row(k - 1) += dz.row(k);
      if (!system_.is_fixed(i + 1, k)) adjoint_[i + 1].row(k - 1) += dz.row(S + k);
    }
  }
  const double f = std::max(cost, 0.0) / cost_scale_ +
                   time_weight_ * free_duration() / time_scale_ + kPenaltyWeight * total;
  if (!any) return f;
  system_.substitute(adjoint_);
  for (int i : free_) {
    // ∂Q(T)/∂T z, row j: T^{k(j)−2s} ((k(j)+1−2s) (Q z̃)_j + (Q K z̃)_j).
    double power[S];
    EndValues scaled = scaled_end_values(i, power);
    const EndValues& y = cost_products_[i];
    for (int l = 0; l < kCount; ++l) scaled.row(l) *= static_cast<double>(l % S);
    const EndValues yk = cost_matrix * scaled;
    double base = 1.0;  // T^{−2s}
    for (int e = 0; e < 2 * S; ++e) base /= T_[i];
    double implicit = 0.0;
    for (int k = 1; k < S; ++k) {
      const double factor = base * power[k];
      const double order_term = k + 1 - 2 * S;
      implicit +=
          factor * (adjoint_[i].row(k - 1).dot(order_term * y.row(k) + yk.row(k)) +
                    adjoint_[i + 1].row(k - 1).dot(order_term * y.row(S + k) + yk.row(S + k)));
    }
    gradient_[i] -= kPenaltyWeight * implicit;
  }
  return f;
}

template void Allocator<2>::scale_to_limits();
template double Allocator<2>::sampled_limit_ratio() const;
template double Allocator<2>::evaluate(bool);
template void Allocator<3>::scale_to_limits();
template double Allocator<3>::sampled_limit_ratio() const;
template double Allocator<3>::evaluate(bool);
template void Allocator<4>::scale_to_limits();
template double Allocator<4>::sampled_limit_ratio() const;
template double Allocator<4>::evaluate(bool);

}  // namespace dyntraj::detail
