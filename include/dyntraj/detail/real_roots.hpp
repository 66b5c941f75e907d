#pragma once
/// Real roots of a polynomial in a closed interval, to full double precision.
///
/// Method (Rolle's theorem): between two consecutive real roots of p' the polynomial p is
/// monotone, so it has at most one root there, and that root is bracketed by a sign change. The
/// roots of p' come from p'' the same way, and so on down to a derivative that provably has at most
/// one root in the interval. That level is found with Descartes' rule of signs in the Bernstein
/// basis: the number of sign changes of the Bernstein coefficients on [0, 1] bounds the number of
/// roots in (0, 1) and has the same parity; the coefficients of a derivative are differences of
/// those of the polynomial, so testing every level costs O(n) after one O(n²) conversion. Each
/// bracket is polished by Newton's method safeguarded by bisection.
///
/// Even-multiplicity roots, where p touches zero without changing sign, sit at roots of p'; they
/// are reported when |p| there is within Horner's round-off bound. Roots closer together than the
/// polynomial's conditioning allows (a k-fold cluster is only determined to about ε^(1/k)) may be
/// reported once or several times. The zero polynomial is reported as having no roots.
///
/// Callers with a choice should pass the polynomial in a variable scaled to the interval (for a
/// segment, u = τ/T ∈ [0, 1]): its coefficients are then of one size whether T is 0.01 s or 100 s.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dyntraj/error.hpp"
#include "dyntraj/polynomial.hpp"

namespace dyntraj::detail {

/// Highest degree the root finder handles, after trailing zero coefficients are dropped.
inline constexpr int kMaxRootDegree = 32;

/// C(n, k) for n, k ≤ kMaxRootDegree (0 for k > n), exact in double: C(32, 16) < 2^53.
inline constexpr auto kBinomial = [] {
  std::array<std::array<double, kMaxRootDegree + 1>, kMaxRootDegree + 1> b{};
  for (int n = 0; n <= kMaxRootDegree; ++n) {
    b[n][0] = 1.0;
    for (int k = 1; k <= n; ++k) b[n][k] = b[n - 1][k - 1] + b[n - 1][k];
  }
  return b;
}();

/// Bernstein coefficients on [0, 1] of Σ_{j≤n} a[j] u^j: b_i = Σ_{j≤i} C(i, j)/C(n, j) · a_j.
/// `b` may not alias `a`. O(n²) additions.
inline void bernstein_from_power(const double* a, int n, double* b) noexcept {
  for (int j = 0; j <= n; ++j) b[j] = a[j] / kBinomial[n][j];
  // Σ_j C(i, j) x_j for every i at once: n passes of running sums (Pascal's rule).
  for (int r = 1; r <= n; ++r)
    for (int i = n; i >= r; --i) b[i] += b[i - 1];
}

/// Coefficients in u of Σ_{j≤n} c[j] x^j with x = lo + width·u (a Taylor shift by lo, then a
/// scaling by width^j). `q` may not alias `c`. O(n²).
inline void to_unit_interval(const double* c, int n, double lo, double width, double* q) noexcept {
  for (int j = 0; j <= n; ++j) q[j] = c[j];
  if (lo != 0.0)
    for (int r = 0; r < n; ++r)  // repeated synthetic division by (x − lo)
      for (int j = n - 1; j >= r; --j) q[j] += lo * q[j + 1];
  if (width != 1.0) {
    double power = 1.0;
    for (int j = 1; j <= n; ++j) q[j] *= (power *= width);
  }
}

/// p(x) of degree n with a bound on the rounding error of Horner's rule:
/// |computed − exact| ≤ γ_{2n} Σ|c_j||x|^j (Higham, Accuracy and Stability, eq. 5.3), widened a
/// little for the rounding already in the coefficients.
struct BoundedValue {
  double value;
  double error_bound;
  /// −1, 0 or +1; 0 when the sign is not determined by the computed value.
  [[nodiscard]] int sign() const noexcept {
    return std::abs(value) <= error_bound ? 0 : (value > 0.0 ? 1 : -1);
  }
};
[[nodiscard]] inline BoundedValue evaluate_bounded(const double* c, int n, double x) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const double ax = std::abs(x);
  double value = c[n], magnitude = std::abs(c[n]);
  for (int j = n - 1; j >= 0; --j) {
    value = value * x + c[j];
    magnitude = magnitude * ax + std::abs(c[j]);
  }
  return {value, (2 * n + 4) * kEps * magnitude};
}

/// The root in (a, b) of Σ_{j≤n} c[j] x^j, given values fa, fb of opposite signs at a and b.
/// Newton's method, with a bisection whenever Newton leaves the bracket or fails to halve the step
/// before last, so it converges quadratically near a simple root and never diverges.
[[nodiscard]] inline double polish_root(const double* c, int n, double a, double b, double fa,
                                        double fb) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const bool negative_at_a = fa < 0.0;
  double x = a - fa * (b - a) / (fb - fa);  // regula falsi start
  if (!(x > a && x < b)) x = 0.5 * (a + b);
  double step = b - a, step_before = b - a;
  for (int iteration = 0; iteration < 100; ++iteration) {
    double f = c[n], df = 0.0;
    for (int j = n - 1; j >= 0; --j) {
      df = df * x + f;
      f = f * x + c[j];
    }
    if (f == 0.0) return x;
    ((f < 0.0) == negative_at_a ? a : b) = x;
    double next = x - f / df;
    if (!(next > a && next < b) || std::abs(next - x) > 0.5 * step_before) next = 0.5 * (a + b);
    step_before = step;
    step = std::abs(next - x);
    x = next;
    if (step <= 2.0 * kEps * std::abs(x) ||
        b - a <= 2.0 * kEps * std::max(std::abs(a), std::abs(b)))
      return x;
  }
  return x;
}

/// Roots in [lo, hi] of Σ_{j<count} c[j] x^j, ascending, written to `roots` (room for `count`
/// values needed: at most one per interior root of p' plus the two ends); returns how many, or −1
/// when the degree (trailing zeros and negligible leading terms dropped) exceeds kMaxRootDegree.
/// Needs finite lo ≤ hi and finite coefficients. No allocation.
///
/// The Bernstein test runs on p(lo + (hi − lo)u); values and polishing use the coefficients as
/// given, so a shift of the interval costs no accuracy (a Taylor shift can lose many digits: the
/// Chebyshev polynomial T_30 on [−1, 1] has coefficients below 2^29 but on [0, 1] of order 10^17).
inline int real_roots_in(const double* c_in, int count, double lo, double hi,
                         double* roots) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  constexpr int kSize = kMaxRootDegree + 1;
  while (count > 0 && c_in[count - 1] == 0.0) --count;
  if (count == 0) return 0;  // the zero polynomial
  if (lo == hi) {            // a single point: a root or not
    if (evaluate_bounded(c_in, count - 1, lo).sign() != 0) return 0;
    roots[0] = lo;
    return 1;
  }
  // A leading term below ε·Σ|c_j|m^j (m = max|x| on the interval) changes p there by less than
  // its own rounding: it carries no information, only lengthens the descent and pulls in roots
  // from far away.
  int n = count - 1;
  const double m = std::max(std::abs(lo), std::abs(hi));
  double magnitude = 0.0;
  for (int j = n; j >= 0; --j) magnitude = magnitude * m + std::abs(c_in[j]);
  if (std::isfinite(magnitude))
    while (n > 0 && std::abs(c_in[n]) * (m == 1.0 ? 1.0 : std::pow(m, n)) <= kEps * magnitude) --n;
  if (n > kMaxRootDegree) return -1;
  // Normalise by a power of two (exact, roots unchanged) so that max|c_j| ∈ [0.5, 1).
  double largest = 0.0;
  for (int j = 0; j <= n; ++j) largest = std::max(largest, std::abs(c_in[j]));
  if (n == 0 && c_in[0] == 0.0) return 0;  // nothing above round-off is left
  int exponent = 0;
  std::frexp(largest, &exponent);
  const double normaliser = std::ldexp(1.0, -exponent);
  double c[kSize] = {};  // filled up to n below; zeroed so GCC sees it initialised
  for (int j = 0; j <= n; ++j) c[j] = c_in[j] * normaliser;
  if (n == 0) return 0;  // a nonzero constant

  // Descent: the first derivative order d whose Bernstein coefficients on [lo, hi] show ≤ 1 sign
  // change with every coefficient clear of round-off, so p^(d) has at most one root there. The
  // error bound starts from the conversion ((n+1)ε·max|q_j|) plus the Taylor shift (γ_2n times
  // the shift of |c| by |lo|) and at most doubles with each difference.
  const double width = hi - lo;
  double q[kSize], bernstein[kSize];
  to_unit_interval(c, n, lo, width, q);
  double error = 0.0;
  for (int j = 0; j <= n; ++j) error = std::max(error, std::abs(q[j]));
  if (lo != 0.0) {
    double absolute[kSize], shifted[kSize];
    for (int j = 0; j <= n; ++j) absolute[j] = std::abs(c[j]);
    to_unit_interval(absolute, n, std::abs(lo), width, shifted);
    error += 2.0 * n * *std::max_element(shifted, shifted + n + 1);
  }
  error *= (n + 1) * kEps;
  bernstein_from_power(q, n, bernstein);
  int depth = 0, top_changes = 0;
  int length = n + 1;
  for (double tolerance = 2.0 * error; length > 1; --length, ++depth, tolerance *= 2.0) {
    bool clear = true;
    top_changes = 0;
    for (int i = 0; i < length && clear; ++i) {
      clear = std::abs(bernstein[i]) > tolerance;
      if (i > 0) top_changes += (bernstein[i] > 0.0) != (bernstein[i - 1] > 0.0);
    }
    if (clear && top_changes <= 1) break;
    for (int i = 0; i + 1 < length; ++i) bernstein[i] = bernstein[i + 1] - bernstein[i];
  }

  // Rolle ascent. level[j] = C(j + k, k)·c_{j+k} are the coefficients of p^(k)/k! (degree n − k).
  double level[kSize];
  double found[kSize + 1], next[kSize + 1], partition[kSize + 2];
  const auto load_level = [&](int k) {
    for (int j = 0; j <= n - k; ++j) level[j] = kBinomial[j + k][k] * c[j + k];
  };
  // The top level has at most one root, and its Bernstein certificate decides: the end
  // coefficients are p^(d)(lo) and p^(d)(hi) up to a common positive factor, clear of round-off, so
  // one sign change means one root inside and none on the ends. (Trusting evaluation here instead
  // could call an end "zero" and so miss the root inside, where p^(d) need not be monotone.)
  int found_count = 0;
  if (length > 1 && top_changes == 1) {
    load_level(depth);
    found[found_count++] =
        polish_root(level, n - depth, lo, hi, bernstein[0], bernstein[length - 1]);
  }
  // Below it, between consecutive roots of level k + 1 the level-k polynomial is monotone: one
  // root where the signs at the ends differ, a touching root where the value is within round-off.
  for (int k = depth - 1; k >= 0; --k) {
    const int degree = n - k;
    load_level(k);
    int points = 0;
    partition[points++] = lo;
    for (int r = 0; r < found_count; ++r)
      if (found[r] > partition[points - 1] && found[r] < hi) partition[points++] = found[r];
    partition[points++] = hi;

    int next_count = 0;
    BoundedValue left = evaluate_bounded(level, degree, partition[0]);
    if (left.sign() == 0) next[next_count++] = partition[0];
    for (int i = 1; i < points; ++i) {
      const BoundedValue right = evaluate_bounded(level, degree, partition[i]);
      if (left.sign() * right.sign() < 0)
        next[next_count++] =
            polish_root(level, degree, partition[i - 1], partition[i], left.value, right.value);
      if (right.sign() == 0) next[next_count++] = partition[i];
      left = right;
    }
    std::copy(next, next + next_count, found);
    found_count = next_count;
  }
  // Polished roots may land on a partition point: keep the list strictly increasing.
  int out = 0;
  for (int r = 0; r < found_count; ++r)
    if (out == 0 || found[r] > roots[out - 1]) roots[out++] = found[r];
  return out;
}

/// The real roots of p in [lo, hi], ascending (see the file comment for multiple roots and the
/// zero polynomial). Throws InvalidInput unless lo and hi are finite with lo ≤ hi, the coefficients
/// are finite and the degree is at most kMaxRootDegree.
[[nodiscard]] inline std::vector<double> real_roots_in(const Polynomial& p, double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
    throw InvalidInput("real_roots_in: the interval [lo, hi] must be finite with lo <= hi, got [" +
                       std::to_string(lo) + ", " + std::to_string(hi) + "]");
  const std::vector<double>& c = p.coefficients();
  for (std::size_t j = 0; j < c.size(); ++j)
    if (!std::isfinite(c[j]))
      throw InvalidInput("real_roots_in: coefficient " + std::to_string(j) + " is not finite");
  std::vector<double> roots(c.size() + 1);
  const int count = real_roots_in(c.data(), static_cast<int>(c.size()), lo, hi, roots.data());
  if (count < 0)
    throw InvalidInput("real_roots_in: degree " + std::to_string(p.degree()) + " exceeds " +
                       std::to_string(kMaxRootDegree));
  roots.resize(count);
  return roots;
}

}  // namespace dyntraj::detail
