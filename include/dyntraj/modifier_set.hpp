#pragma once
/// The sum Σ_i Σ_j M_ij(t) of the paper's F(t) = P(t) + Σ M(t), evaluated in O(log n + k), for
/// any modifier kind with a window (Gaussian: GaussianModifier, compact bump: BumpModifier).

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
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

}  // namespace detail

/// What BasicModifierSet needs from a modifier kind: `Term`, the packed data the set stores and
/// evaluate reads (with `start` = window_start() and `window_end`), `make_term` and its exact
/// inverse `modifier`, `check` (throws InvalidInput naming the field, allocates nothing unless it
/// throws) and `weights` (the five derivative weights at t, noexcept). The modifier itself
/// provides window_start() and window_end().
template <class Modifier>
struct ModifierTraits;

template <>
struct ModifierTraits<GaussianModifier> {
  /// One cache line: what evaluate reads plus σ, so the modifier can be given back exactly.
  struct Term {
    Eigen::Vector3d amplitude;  ///< A [m]
    double mu;                  ///< µ [s]
    double sigma;               ///< σ [s]
    double inverse_sigma;       ///< 1/σ [1/s]
    double start;               ///< µ − Wσ [s]
    double window_end;          ///< µ + Wσ [s]
  };
  static_assert(sizeof(Term) == 64);
  [[nodiscard]] static Term make_term(const GaussianModifier& m) noexcept {
    return {m.amplitude, m.mu, m.sigma, 1.0 / m.sigma, m.window_start(), m.window_end()};
  }
  [[nodiscard]] static GaussianModifier modifier(const Term& term) noexcept {
    return {term.amplitude, term.mu, term.sigma};
  }
  static void check(const GaussianModifier& m, const char* name) { detail::check_modifier(m, name); }
  [[nodiscard]] static std::array<double, 5> weights(const Term& term, double t) noexcept {
    return detail::gaussian_weights(term.mu, term.inverse_sigma, t);
  }
};

template <>
struct ModifierTraits<BumpModifier> {
  /// One cache line, both 1/w precomputed.
  struct Term {
    Eigen::Vector3d amplitude;    ///< A [m]
    double mu;                    ///< µ [s]
    double start;                 ///< window start [s]
    double window_end;            ///< window end [s]
    double inverse_width_before;  ///< 1/(µ − start) [1/s]
    double inverse_width_after;   ///< 1/(end − µ) [1/s]
  };
  static_assert(sizeof(Term) == 64);
  [[nodiscard]] static Term make_term(const BumpModifier& m) noexcept {
    return {m.amplitude, m.mu, m.start, m.end, 1.0 / m.width_before(), 1.0 / m.width_after()};
  }
  [[nodiscard]] static BumpModifier modifier(const Term& term) noexcept {
    return {term.amplitude, term.mu, term.start, term.window_end};
  }
  static void check(const BumpModifier& m, const char* name) { BumpModifier::check(m, name); }
  [[nodiscard]] static std::array<double, 5> weights(const Term& term, double t) noexcept {
    return detail::bump_weights(term.mu, term.start, term.window_end, term.inverse_width_before,
                                term.inverse_width_after, t);
  }
};

/// A collection of modifiers of one kind, built at setup time and then evaluated on the real-time
/// path. `ModifierSet` holds Gaussians, `BumpModifierSet` bumps.
///
/// Each modifier contributes only inside its window [window_start(), window_end()]. For a
/// Gaussian that is [µ − Wσ, µ + Wσ], W = GaussianModifier::kWindowSigmas; outside it every
/// derivative up to snap is below 1e-12·|A|/σ^k and is dropped. A bump is exactly zero outside.
/// `evaluate(t)` binary-searches the window starts for the candidates whose start lies in
/// [t − widest window, t] and sums those whose window still contains t: O(log n + k) for k
/// candidates, instead of the paper's O(n) sum over every modifier.
///
/// Invariant: every modifier is valid (ModifierTraits<Modifier>::check); `terms_[i]` is
/// ModifierTraits<Modifier>::make_term of the i-th modifier in window-start order (ties in
/// insertion order); `widest_window_` ≥ the width of every window held. Only the terms are stored
/// (one cache line each): modifiers() rebuilds the modifiers from them exactly.
/// Thread-safety: const calls (evaluate, size, modifiers) may run concurrently; add, remove_expired,
/// reserve and clear must not run concurrently with anything else on the same set. The usual
/// pattern is to build a new set (or copy and add) off the real-time thread and publish it whole.
/// `evaluate` is noexcept, does not allocate and always returns finite values.
template <class Modifier>
class BasicModifierSet {
  using Traits = ModifierTraits<Modifier>;
  using Term = typename Traits::Term;

 public:
  BasicModifierSet() = default;

  /// Adds a modifier, keeping the set sorted: O(d) for d held windows that start later (0 when
  /// modifiers arrive in window-start order, a few when they arrive in time order), O(n) worst
  /// case. Throws InvalidInput naming the bad field ("modifier.sigma ...") if the modifier is
  /// invalid; the set is then unchanged (also on std::bad_alloc).
  void add(const Modifier& modifier) {
    Traits::check(modifier, "modifier");
    const Term term = Traits::make_term(modifier);
    terms_.push_back(term);  // strong guarantee; the moves below cannot throw
    // Move the new term down past the later starts, scanning from the back: modifiers arrive
    // roughly in time order, so that is a few steps, cheaper than a binary search plus insert.
    Term* const terms = terms_.data();
    std::size_t i = terms_.size() - 1;
    for (; i > 0 && terms[i - 1].start > term.start; --i) terms[i] = terms[i - 1];
    terms[i] = term;
    widest_window_ = std::max(widest_window_, term.window_end - term.start);
  }

  /// Reserves storage for n modifiers so the next adds up to n do not allocate.
  void reserve(std::size_t n) { terms_.reserve(n); }

  /// Drops every modifier whose window ended before t (window_end() < t). Evaluation at any
  /// time ≥ t is unchanged. Keeps capacity; does not allocate.
  void remove_expired(double t) noexcept {
    std::size_t kept = 0;
    widest_window_ = 0.0;
    for (const Term& term : terms_) {
      if (term.window_end < t) continue;
      terms_[kept++] = term;
      widest_window_ = std::max(widest_window_, term.window_end - term.start);
    }
    terms_.resize(kept);
  }

  /// Removes every modifier; keeps capacity.
  void clear() noexcept {
    terms_.clear();
    widest_window_ = 0.0;
  }

  [[nodiscard]] std::size_t size() const noexcept { return terms_.size(); }
  [[nodiscard]] bool empty() const noexcept { return terms_.empty(); }
  /// The modifiers, sorted by window start (ties in insertion order), equal to those added.
  /// Allocates: not for the real-time path.
  [[nodiscard]] std::vector<Modifier> modifiers() const {
    std::vector<Modifier> result;
    result.reserve(terms_.size());
    for (const Term& term : terms_) result.push_back(Traits::modifier(term));
    return result;
  }

  /// Σ M(t) and its derivatives up to snap, over the modifiers whose window contains t
  /// (window_start() ≤ t ≤ window_end()). A NaN or infinite t gives the zero state.
  [[nodiscard]] State evaluate(double t) const noexcept {
    if (!std::isfinite(t) || terms_.empty()) return {};
    // Every window containing t starts in [t − widest, t]; the margin of a few ulps keeps rounding
    // in the window ends and in this subtraction from skipping a window that contains t.
    const double margin = 8.0 * std::numeric_limits<double>::epsilon() * (std::abs(t) + widest_window_);
    const auto first =
        std::ranges::lower_bound(terms_, t - widest_window_ - margin, {}, &Term::start);
    const auto last = std::ranges::upper_bound(first, terms_.end(), t, {}, &Term::start);
    // A batch at a time: (1) pick the candidates whose window has not ended (about half) without
    // a branch per candidate, which would mispredict; (2) their weights, calling exp; (3) the sums,
    // in order. Apart, (3) keeps the sums in registers: every SSE register is clobbered by a call.
    constexpr std::ptrdiff_t kBatch = 32;
    const Term* active[kBatch];
    std::array<double, 5> weights[kBatch];
    detail::DerivativeSums sums;
    for (auto batch = first; batch < last;) {
      const auto batch_end = batch + std::min(kBatch, last - batch);
      std::ptrdiff_t count = 0;
      for (; batch < batch_end; ++batch) {
        active[count] = &*batch;
        count += t <= batch->window_end ? 1 : 0;
      }
      for (std::ptrdiff_t k = 0; k < count; ++k) weights[k] = Traits::weights(*active[k], t);
      for (std::ptrdiff_t k = 0; k < count; ++k) sums.add(active[k]->amplitude, weights[k]);
    }
    return sums.state();
  }

 private:
  std::vector<Term> terms_;     ///< ascending start, ties in insertion order
  double widest_window_ = 0.0;  ///< ≥ every window_end − start [s]
};

/// The paper's sum of Gaussian modifiers.
using ModifierSet = BasicModifierSet<GaussianModifier>;
/// A sum of compact bump modifiers (exactly zero outside their windows).
using BumpModifierSet = BasicModifierSet<BumpModifier>;

}  // namespace dyntraj
