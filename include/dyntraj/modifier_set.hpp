#pragma once
/// The sum Σ_i Σ_j M_ij(t) of the paper's F(t) = P(t) + Σ M(t), evaluated in O(log n + k), for
/// any modifier kind with a window (Gaussian: GaussianModifier, compact bump: BumpModifier).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "dyntraj/bump_modifier.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/gaussian_modifier.hpp"
#include "dyntraj/state.hpp"

namespace dyntraj {

/// What BasicModifierSet needs from a modifier kind: `Term`, the packed data evaluate reads (with a
/// `window_end` member), `make_term`, `check` (throws InvalidInput naming the field, allocates
/// nothing unless it throws) and `add` (adds the term's derivatives 0..4 at t, noexcept). The
/// modifier itself provides window_start() and window_end().
template <class Modifier>
struct ModifierTraits;

template <>
struct ModifierTraits<GaussianModifier> {
  /// Packed (48 bytes), 1/σ precomputed.
  struct Term {
    Eigen::Vector3d amplitude;  ///< A [m]
    double mu;                  ///< µ [s]
    double inverse_sigma;       ///< 1/σ [1/s]
    double window_end;          ///< µ + Wσ [s]
  };
  [[nodiscard]] static Term make_term(const GaussianModifier& m) noexcept {
    return {m.amplitude, m.mu, 1.0 / m.sigma, m.window_end()};
  }
  static void check(const GaussianModifier& m, const char* name) { detail::check_modifier(m, name); }
  // Same expressions as GaussianModifier::evaluate, accumulated in place with 1/σ precomputed.
  static void add(const Term& term, double t, State& sum) noexcept {
    detail::add_gaussian(term.amplitude, term.mu, term.inverse_sigma, t, sum);
  }
};

template <>
struct ModifierTraits<BumpModifier> {
  /// Packed (64 bytes, one cache line), both 1/w precomputed.
  struct Term {
    Eigen::Vector3d amplitude;    ///< A [m]
    double mu;                    ///< µ [s]
    double start;                 ///< window start [s]
    double window_end;            ///< window end [s]
    double inverse_width_before;  ///< 1/(µ − start) [1/s]
    double inverse_width_after;   ///< 1/(end − µ) [1/s]
  };
  [[nodiscard]] static Term make_term(const BumpModifier& m) noexcept {
    return {m.amplitude, m.mu, m.start, m.end, 1.0 / m.width_before(), 1.0 / m.width_after()};
  }
  static void check(const BumpModifier& m, const char* name) { BumpModifier::check(m, name); }
  // Same expressions as BumpModifier::evaluate.
  static void add(const Term& term, double t, State& sum) noexcept {
    detail::add_bump(term.amplitude, term.mu, term.start, term.window_end, term.inverse_width_before,
                     term.inverse_width_after, t, sum);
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
/// Invariant: every modifier is valid (ModifierTraits<Modifier>::check); `modifiers_` is sorted by window
/// start (ties in insertion order); `starts_[i]` is modifiers_[i].window_start() and `terms_[i]`
/// is ModifierTraits<Modifier>::make_term(modifiers_[i]);
/// `widest_window_` ≥ the width of every window held.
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

  /// Adds a modifier, keeping the set sorted (O(n) worst case, O(1) when modifiers arrive in
  /// window-start order). Throws InvalidInput naming the bad field ("modifier.sigma ...") if the
  /// modifier is invalid; the set is then unchanged (also on std::bad_alloc).
  void add(const Modifier& modifier) {
    Traits::check(modifier, "modifier");
    if (modifiers_.size() == modifiers_.capacity()) reserve(std::max<std::size_t>(8, 2 * modifiers_.size()));
    const double start = modifier.window_start();
    const auto position = std::upper_bound(starts_.begin(), starts_.end(), start);
    const auto index = position - starts_.begin();
    // Capacity is in place for both vectors, so neither insert can throw: the set stays consistent.
    starts_.insert(position, start);
    modifiers_.insert(modifiers_.begin() + index, modifier);
    terms_.insert(terms_.begin() + index, Traits::make_term(modifier));
    widest_window_ = std::max(widest_window_, width(modifier));
  }

  /// Reserves storage for n modifiers so the next adds up to n do not allocate.
  void reserve(std::size_t n) {
    starts_.reserve(n);
    modifiers_.reserve(n);
    terms_.reserve(n);
  }

  /// Drops every modifier whose window ended before t (window_end() < t). Evaluation at any
  /// time ≥ t is unchanged. Keeps capacity; does not allocate.
  void remove_expired(double t) noexcept {
    std::size_t kept = 0;
    widest_window_ = 0.0;
    for (std::size_t i = 0; i < modifiers_.size(); ++i) {
      if (modifiers_[i].window_end() < t) continue;
      modifiers_[kept] = modifiers_[i];
      starts_[kept] = starts_[i];
      terms_[kept] = terms_[i];
      widest_window_ = std::max(widest_window_, width(modifiers_[kept]));
      ++kept;
    }
    modifiers_.resize(kept);
    starts_.resize(kept);
    terms_.resize(kept);
  }

  /// Removes every modifier; keeps capacity.
  void clear() noexcept {
    modifiers_.clear();
    starts_.clear();
    terms_.clear();
    widest_window_ = 0.0;
  }

  [[nodiscard]] std::size_t size() const noexcept { return modifiers_.size(); }
  [[nodiscard]] bool empty() const noexcept { return modifiers_.empty(); }
  /// The modifiers, sorted by window start.
  [[nodiscard]] std::span<const Modifier> modifiers() const noexcept { return modifiers_; }

  /// Σ M(t) and its derivatives up to snap, over the modifiers whose window contains t
  /// (window_start() ≤ t ≤ window_end()). A NaN or infinite t gives the zero state.
  [[nodiscard]] State evaluate(double t) const noexcept {
    State sum;
    if (!std::isfinite(t) || starts_.empty()) return sum;
    // Every window containing t starts in [t − widest, t]; the margin of a few ulps keeps rounding
    // in the window ends and in this subtraction from skipping a window that contains t.
    const double margin = 8.0 * std::numeric_limits<double>::epsilon() * (std::abs(t) + widest_window_);
    const auto first = std::lower_bound(starts_.begin(), starts_.end(), t - widest_window_ - margin);
    const auto last = std::upper_bound(first, starts_.end(), t);
    for (auto i = static_cast<std::size_t>(first - starts_.begin()),
              end = static_cast<std::size_t>(last - starts_.begin());
         i < end; ++i) {
      const Term& term = terms_[i];
      if (t > term.window_end) continue;
      Traits::add(term, t, sum);
    }
    return sum;
  }

 private:
  [[nodiscard]] static double width(const Modifier& m) noexcept {
    return m.window_end() - m.window_start();
  }

  std::vector<double> starts_;       ///< window starts, ascending [s]
  std::vector<Modifier> modifiers_;  ///< same order as starts_
  std::vector<Term> terms_;          ///< terms_[i] = Traits::make_term(modifiers_[i])
  double widest_window_ = 0.0;       ///< max window width [s]
};

/// The paper's sum of Gaussian modifiers.
using ModifierSet = BasicModifierSet<GaussianModifier>;
/// A sum of compact bump modifiers (exactly zero outside their windows).
using BumpModifierSet = BasicModifierSet<BumpModifier>;

}  // namespace dyntraj
