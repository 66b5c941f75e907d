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
#include <span>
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
/// evaluate reads (with `start` = window_start()), `make_term` and its exact inverse `modifier`,
/// `window_end`, `check` (throws InvalidInput naming the field, allocates nothing unless it
/// throws), `plainly_valid` (a cheap sufficient condition for check to pass, noexcept) and
/// `weights` (the five derivative weights at t of up to detail::kEvaluationBatch terms, noexcept).
/// The modifier itself provides window_start() and window_end().
template <class Modifier>
struct ModifierTraits;

template <>
struct ModifierTraits<GaussianModifier> {
  /// A, µ, σ and the sort key: 48 bytes, because Gaussians arriving in time order are not in
  /// window-start order (µ − Wσ) and an add moves the later-starting terms up; no 1/σ, so an add
  /// does not divide (evaluate divides for the modifiers it sums, two at a time).
  struct Term {
    Eigen::Vector3d amplitude;  ///< A [m]
    double mu;                  ///< µ [s]
    double sigma;               ///< σ [s]
    double start;               ///< µ − Wσ [s]
  };
  static_assert(sizeof(Term) == 48);
  [[nodiscard]] static Term make_term(const GaussianModifier& m) noexcept {
    return {m.amplitude, m.mu, m.sigma, m.window_start()};
  }
  [[nodiscard]] static GaussianModifier modifier(const Term& term) noexcept {
    return {term.amplitude, term.mu, term.sigma};
  }
  /// Exactly GaussianModifier::window_end().
  [[nodiscard]] static double window_end(const Term& term) noexcept {
    return term.mu + GaussianModifier::kWindowSigmas * term.sigma;
  }
  static void check(const GaussianModifier& m, const char* name) { detail::check_modifier(m, name); }
  [[nodiscard]] static bool plainly_valid(const GaussianModifier& m) noexcept {
    return detail::modifier_plainly_valid(m);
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
  [[nodiscard]] static double window_end(const Term& term) noexcept { return term.end; }
  static void check(const BumpModifier& m, const char* name) { BumpModifier::check(m, name); }
  [[nodiscard]] static bool plainly_valid(const BumpModifier& m) noexcept {
    return BumpModifier::plainly_valid(m);
  }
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
/// (ModifierTraits<Modifier>::Term, 48 or 64 bytes): modifiers() rebuilds the modifiers exactly.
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
    terms_.push_back(Traits::make_term(modifier));  // strong guarantee; the rest cannot throw
    const Term* const added = &terms_.back();
    widen_to(*added);  // before sink moves it
    if (added != terms_.data() && added[-1].start > added->start) [[unlikely]]
      sink(terms_.size() - 1);
  }

  /// Adds every modifier of `batch`, as if one by one in order (the same set, bit for bit), with
  /// one validation pass, at most one allocation and one insertion pass. Throws InvalidInput
  /// naming the first invalid one and its field ("modifiers[3].sigma ...") with the set unchanged
  /// (also on std::bad_alloc); into storage reserved for them it does not allocate.
  void add(std::span<const Modifier> batch) {
    for (std::size_t i = 0; i < batch.size(); ++i)
      if (!Traits::plainly_valid(batch[i])) [[unlikely]]
        Traits::check(batch[i], ("modifiers[" + std::to_string(i) + "]").c_str());
    if (terms_.capacity() - terms_.size() < batch.size())  // the only step that can throw
      terms_.reserve(std::max(terms_.size() + batch.size(), 2 * terms_.capacity()));  // amortised
    const std::size_t first_new = terms_.size();
    for (const Modifier& m : batch) {
      terms_.push_back(Traits::make_term(m));
      widen_to(terms_.back());
    }
    // Insertion sort of the new ones into place: stable, in place, and close to linear for
    // modifiers that arrive roughly in order.
    Term* const terms = terms_.data();
    for (std::size_t i = std::max<std::size_t>(first_new, 1); i < terms_.size(); ++i)
      if (terms[i - 1].start > terms[i].start) sink(i);
  }

  /// Reserves storage for n modifiers so the next adds up to n do not allocate.
  void reserve(std::size_t n) { terms_.reserve(n); }

  /// Drops every modifier whose window ended before t (window_end() < t). Evaluation at any
  /// time ≥ t is unchanged. Keeps capacity; does not allocate.
  void remove_expired(double t) noexcept {
    std::size_t kept = 0;
    widest_window_ = 0.0;
    for (const Term& term : terms_) {
      if (Traits::window_end(term) < t) continue;
      terms_[kept++] = term;
      widest_window_ = std::max(widest_window_, Traits::window_end(term) - term.start);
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
    const Term* first = std::to_address(
        std::ranges::lower_bound(terms_, t - widest_window_ - margin, {}, &Term::start));
    const Term* const last = std::to_address(
        std::ranges::upper_bound(first, std::to_address(terms_.end()), t, {}, &Term::start));
    // A batch at a time: (1) pick the candidates whose window has not ended (about half) without
    // a branch per candidate, which would mispredict; (2) their weights, two at a time where it
    // pays (divisions, exp); (3) the sums, in order. Apart, (3) keeps the sums in registers:
    // every SSE register is clobbered by a call.
    const Term* active[detail::kEvaluationBatch];
    std::array<double, 5> weights[detail::kEvaluationBatch];
    detail::DerivativeSums sums;
    while (first < last) {
      const Term* const batch_end = first + std::min(detail::kEvaluationBatch, last - first);
      std::ptrdiff_t count = 0;
      for (; first < batch_end; ++first) {
        active[count] = first;
        count += t <= Traits::window_end(*first) ? 1 : 0;
      }
      Traits::weights(active, count, t, weights);
      for (std::ptrdiff_t k = 0; k < count; ++k) sums.add(active[k]->amplitude, weights[k]);
    }
    return sums.state();
  }

 private:
  /// Keeps widest_window_ ≥ the term's window. A branch that is almost never taken rather than
  /// std::max: the max would chain every add to the previous one through a store and a reload.
  void widen_to(const Term& term) noexcept {
    const double width = Traits::window_end(term) - term.start;
    if (width > widest_window_) [[unlikely]]
      widest_window_ = width;
  }

  /// Moves terms_[i] down past the earlier terms that start later (stable: not past equal starts).
  void sink(std::size_t i) noexcept {
    Term* const terms = terms_.data();
    const Term term = terms[i];
    for (; i > 0 && terms[i - 1].start > term.start; --i) terms[i] = terms[i - 1];
    terms[i] = term;
  }

  std::vector<Term> terms_;     ///< ascending start, ties in insertion order
  double widest_window_ = 0.0;  ///< ≥ every window_end − start [s]
};

/// The paper's sum of Gaussian modifiers.
using ModifierSet = BasicModifierSet<GaussianModifier>;
/// A sum of compact bump modifiers (exactly zero outside their windows).
using BumpModifierSet = BasicModifierSet<BumpModifier>;

}  // namespace dyntraj
