#pragma once
/// The sum Σ_i Σ_j M_ij(t) of the paper's F(t) = P(t) + Σ M(t), evaluated in O(log n + k), for
/// any modifier kind with a window (Gaussian: GaussianModifier, compact bump: BumpModifier).

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dyntraj/bump_modifier.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/gaussian_modifier.hpp"
#include "dyntraj/state.hpp"

namespace dyntraj {

namespace detail {

/// Σ A·w_k for k = 0..4, kept in registers: x and y as one SSE2 pair, z alone (a Vector3d update
/// is three scalar operations, and summing into a State in memory reloads and stores it per term).
/// Lane for lane the same products and sums as `state.derivative(k) += amplitude * w[k]`.
class DerivativeSums {
 public:
  void add(const Eigen::Vector3d& amplitude, const std::array<double, 5>& weights) noexcept {
    for (int k = 0; k < 5; ++k) {
      xy_.col(k) += amplitude.head<2>() * weights[k];
      z_[k] += amplitude.z() * weights[k];
    }
  }
  [[nodiscard]] State state() const noexcept {
    State s;
    for (int k = 0; k < 5; ++k) s.derivative(k) = Eigen::Vector3d(xy_(0, k), xy_(1, k), z_[k]);
    return s;
  }

 private:
  Eigen::Matrix<double, 2, 5> xy_ = Eigen::Matrix<double, 2, 5>::Zero();
  std::array<double, 5> z_{};
};

/// The most modifiers BasicModifierSet::evaluate takes through each phase at once (see there).
inline constexpr std::ptrdiff_t kEvaluationBatch = 32;

}  // namespace detail

/// What BasicModifierSet needs from a modifier kind: `Term`, the packed data the set stores and
/// evaluate reads, `make_term` and its exact inverse `modifier`, `window_start` / `window_end`
/// (exactly the modifier's), `key` (the sort key: any value, but the time the modifier is added
/// in flight makes adds appends), `check` (throws InvalidInput naming the field, allocates nothing
/// unless it throws) and `weights` (the five derivative weights at t of up to
/// detail::kEvaluationBatch terms, noexcept).
template <class Modifier>
struct ModifierTraits;

template <>
struct ModifierTraits<GaussianModifier> {
  /// A, µ, σ and the sort key, 48 bytes. The key is µ − 3.5σ, the time t_mod at which the paper's
  /// rule (σ = (µ − t_mod)/3.5) adds the modifier: modifiers added in flight arrive in key order,
  /// so an add appends. (Window-start order, µ − Wσ, is not arrival order: each add moved ~10
  /// later-starting terms up.) No 1/σ: an add does not divide, evaluate divides for the terms it
  /// sums, two at a time.
  struct Term {
    Eigen::Vector3d amplitude;  ///< A [m]
    double mu;                  ///< µ [s]
    double sigma;               ///< σ [s]
    double key;                 ///< switch_on_time() = µ − 3.5σ [s]
  };
  static_assert(sizeof(Term) == 48);
  [[nodiscard]] static Term make_term(const GaussianModifier& m) noexcept {
    return {m.amplitude, m.mu, m.sigma, m.switch_on_time()};
  }
  [[nodiscard]] static GaussianModifier modifier(const Term& term) noexcept {
    return {term.amplitude, term.mu, term.sigma};
  }
  /// Exactly GaussianModifier::window_start() / window_end().
  [[nodiscard]] static double window_start(const Term& term) noexcept {
    return term.mu - GaussianModifier::kWindowSigmas * term.sigma;
  }
  [[nodiscard]] static double window_end(const Term& term) noexcept {
    return term.mu + GaussianModifier::kWindowSigmas * term.sigma;
  }
  [[nodiscard]] static double key(const Term& term) noexcept { return term.key; }
  static void check(const GaussianModifier& m, const char* name) {
    detail::check_modifier(m, name);
  }
  /// weights[i] = detail::gaussian_weights(µ_i, 1/σ_i, t) for the terms[i], bit for bit, with the
  /// divisions and the exps two at a time (detail::exp_nonpositive).
  static void weights(const Term* const* terms, std::ptrdiff_t count, double t,
                      std::array<double, 5>* weights) noexcept {
    double inverse_sigma[detail::kEvaluationBatch];
    double x[detail::kEvaluationBatch];
    double exponent[detail::kEvaluationBatch];
    double g[detail::kEvaluationBatch];
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      inverse_sigma[i] = terms[i]->sigma;
      x[i] = t - terms[i]->mu;
    }
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      inverse_sigma[i] = 1.0 / inverse_sigma[i];
      x[i] *= inverse_sigma[i];
      exponent[i] = -0.5 * (x[i] * x[i]);
    }
    detail::exp_nonpositive(exponent, g, count);
    for (std::ptrdiff_t i = 0; i < count; ++i)
      weights[i] = detail::gaussian_weights_from(x[i], g[i], inverse_sigma[i]);
  }
};

template <>
struct ModifierTraits<BumpModifier> {
  /// The modifier and both 1/w (64 bytes, one cache line): bumps arriving in time order are in
  /// window-start order (start = t_mod), so an add rarely moves terms and the two divisions
  /// (one divpd) are cheaper there than in every evaluate.
  struct Term {
    Eigen::Vector3d amplitude;    ///< A [m]
    double mu;                    ///< µ [s]
    double start;                 ///< window start [s]
    double end;                   ///< window end [s]
    double inverse_width_before;  ///< 1/(µ − start) [1/s]
    double inverse_width_after;   ///< 1/(end − µ) [1/s]
  };
  static_assert(sizeof(Term) == 64);
  [[nodiscard]] static Term make_term(const BumpModifier& m) noexcept {
    const std::array<double, 2> inverse = detail::reciprocals(m.width_before(), m.width_after());
    return {m.amplitude, m.mu, m.start, m.end, inverse[0], inverse[1]};
  }
  [[nodiscard]] static BumpModifier modifier(const Term& term) noexcept {
    return {term.amplitude, term.mu, term.start, term.end};
  }
  [[nodiscard]] static double window_start(const Term& term) noexcept { return term.start; }
  [[nodiscard]] static double window_end(const Term& term) noexcept { return term.end; }
  /// The window start, t_mod: bumps added in flight arrive in this order.
  [[nodiscard]] static double key(const Term& term) noexcept { return term.start; }
  static void check(const BumpModifier& m, const char* name) { BumpModifier::check(m, name); }
  static void weights(const Term* const* terms, std::ptrdiff_t count, double t,
                      std::array<double, 5>* weights) noexcept {
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      const Term& term = *terms[i];
      weights[i] = detail::bump_weights(term.mu, term.start, term.end, term.inverse_width_before,
                                        term.inverse_width_after, t);
    }
  }
};

/// A collection of modifiers of one kind, built at setup time and then evaluated on the real-time
/// path. `GaussianModifierSet` holds Gaussians, `BumpModifierSet` bumps.
///
/// Each modifier contributes only inside its window [window_start(), window_end()]. For a
/// Gaussian that is [µ − Wσ, µ + Wσ], W = GaussianModifier::kWindowSigmas; outside it every
/// derivative up to snap is below 1e-12·|A|/σ^k and is dropped. A bump is exactly zero outside.
/// The set keeps its terms sorted by a key (ModifierTraits::key: the time the modifier is added in
/// flight, t_mod, so in-flight adds are appends) and the largest reach of a window before and
/// after its key. `evaluate(t)` binary-searches the keys for the candidates whose key lies in
/// [t − reach after, t + reach before] and sums those whose window contains t: O(log n + k) for k
/// candidates, instead of the paper's O(n) sum over every modifier.
///
/// Invariant: every modifier is valid (ModifierTraits<Modifier>::check); `terms_[i]` is
/// ModifierTraits<Modifier>::make_term of the i-th modifier in key order (ties in insertion
/// order); `reach_before_` ≥ key − window start and `reach_after_` ≥ window end − key of every
/// term. Only the terms are stored: modifiers() rebuilds the modifiers exactly.
/// Thread-safety: const calls (evaluate, size, modifiers) may run concurrently; add,
/// remove_expired, reserve and clear must not run concurrently with anything else on the same set.
/// The usual pattern is to build a new set (or copy and add) off the real-time thread and publish
/// it whole. `evaluate` is noexcept, does not allocate and always returns finite values.
template <class Modifier>
class BasicModifierSet {
  using Traits = ModifierTraits<Modifier>;
  using Term = typename Traits::Term;

 public:
  BasicModifierSet() = default;

  /// Adds a modifier: an append when it comes in key order (in flight: modifiers added in time
  /// order), otherwise O(d) for the d held terms with a later key. Throws InvalidInput naming the
  /// bad field ("modifier.sigma ...") if the modifier is invalid; the set is then unchanged (also
  /// on std::bad_alloc).
  void add(const Modifier& modifier) {
    Traits::check(modifier, "modifier");
    terms_.push_back(Traits::make_term(modifier));  // strong guarantee; the rest cannot throw
    const Term* const added = &terms_.back();
    widen_to(*added);  // before sink moves it
    if (added != terms_.data() && Traits::key(added[-1]) > Traits::key(*added)) [[unlikely]]
      sink(terms_.size() - 1);
  }

  /// Reserves storage for n modifiers so the next adds up to n do not allocate.
  void reserve(std::size_t n) { terms_.reserve(n); }

  /// Drops every modifier whose window ended before t (window_end() < t). Evaluation at any
  /// time ≥ t is unchanged. Keeps capacity; does not allocate.
  void remove_expired(double t) noexcept {
    std::size_t kept = 0;
    reach_before_ = reach_after_ = 0.0;
    for (const Term& term : terms_) {
      if (Traits::window_end(term) < t) continue;
      terms_[kept++] = term;
      widen_to(term);
    }
    terms_.resize(kept);
  }

  /// Removes every modifier; keeps capacity.
  void clear() noexcept {
    terms_.clear();
    reach_before_ = reach_after_ = 0.0;
  }

  [[nodiscard]] std::size_t size() const noexcept { return terms_.size(); }
  [[nodiscard]] bool empty() const noexcept { return terms_.empty(); }
  /// The modifiers, in key order (ties in insertion order; for modifiers added in time order,
  /// the order they were added), equal to those added. Allocates: not for the real-time path.
  [[nodiscard]] std::vector<Modifier> modifiers() const {
    std::vector<Modifier> result;
    result.reserve(terms_.size());
    for (const Term& term : terms_) result.push_back(Traits::modifier(term));
    return result;
  }

  /// Σ M(t) and its derivatives up to snap, over the modifiers whose window contains t
  /// (window_start() ≤ t ≤ window_end()), summed in key order. A NaN or infinite t gives the
  /// zero state.
  [[nodiscard]] State evaluate(double t) const noexcept {
    if (!std::isfinite(t) || terms_.empty()) return {};
    // Every window containing t has its key in [t − reach_after_, t + reach_before_]; the margin
    // of a few ulps keeps rounding in the reaches and in these sums from skipping one.
    const double margin =
        8.0 * std::numeric_limits<double>::epsilon() * (std::abs(t) + reach_before_ + reach_after_);
    const Term* first = std::to_address(
        std::ranges::lower_bound(terms_, t - reach_after_ - margin, {}, &Traits::key));
    const Term* const last = std::to_address(std::ranges::upper_bound(
        first, std::to_address(terms_.end()), t + reach_before_ + margin, {}, &Traits::key));
    // A batch at a time: (1) pick the candidates whose window contains t without a branch per
    // candidate, which would mispredict; (2) their weights, two at a time where it pays
    // (divisions, exp); (3) the sums, in order. Apart, (3) keeps the sums in registers: every SSE
    // register is clobbered by a call.
    const Term* active[detail::kEvaluationBatch];
    std::array<double, 5> weights[detail::kEvaluationBatch];
    detail::DerivativeSums sums;
    while (first < last) {
      const Term* const batch_end = first + std::min(detail::kEvaluationBatch, last - first);
      std::ptrdiff_t count = 0;
      for (; first < batch_end; ++first) {
        active[count] = first;
        count += static_cast<int>(Traits::window_start(*first) <= t) &
                 static_cast<int>(t <= Traits::window_end(*first));  // branch-free
      }
      Traits::weights(active, count, t, weights);
      for (std::ptrdiff_t k = 0; k < count; ++k) sums.add(active[k]->amplitude, weights[k]);
    }
    return sums.state();
  }

 private:
  /// Keeps the reaches ≥ the term's. Branches that are almost never taken rather than std::max:
  /// the max would chain every add to the previous one through a store and a reload.
  void widen_to(const Term& term) noexcept {
    const double before = Traits::key(term) - Traits::window_start(term);
    const double after = Traits::window_end(term) - Traits::key(term);
    if (before > reach_before_) [[unlikely]]
      reach_before_ = before;
    if (after > reach_after_) [[unlikely]]
      reach_after_ = after;
  }

  /// Moves terms_[i] down past the earlier terms with a later key (stable: not past equal keys).
  void sink(std::size_t i) noexcept {
    Term* const terms = terms_.data();
    const Term term = terms[i];
    for (; i > 0 && Traits::key(terms[i - 1]) > Traits::key(term); --i) terms[i] = terms[i - 1];
    terms[i] = term;
  }

  std::vector<Term> terms_;    ///< ascending key, ties in insertion order
  double reach_before_ = 0.0;  ///< ≥ every key − window start [s]
  double reach_after_ = 0.0;   ///< ≥ every window end − key [s]
};

/// The paper's sum of Gaussian modifiers.
using GaussianModifierSet = BasicModifierSet<GaussianModifier>;
/// A sum of compact bump modifiers (exactly zero outside their windows).
using BumpModifierSet = BasicModifierSet<BumpModifier>;

}  // namespace dyntraj
