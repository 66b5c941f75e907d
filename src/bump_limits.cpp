// The base's heading on a composition of bumps (bump_limits.hpp): bumps move the position only,
// so F's heading on each piece is the base's, Taylor-shifted to the piece's start.

#include "dyntraj/bump_limits.hpp"

#include <algorithm>
#include <vector>

#include "dyntraj/detail/real_roots.hpp"

namespace dyntraj::detail {

PiecewisePolynomial with_base_yaw(const PiecewisePolynomial& f, const PiecewisePolynomial& base,
                                  double t0) {
  if (!base.has_yaw() || f.empty()) return f;
  const int count = base.yaw_coefficient_count();
  std::vector<double> yaw(static_cast<std::size_t>(f.segment_count()) * count, 0.0);
  for (int k = 0; k < f.segment_count(); ++k) {
    const double start = t0 + f.segment_start(k), mid = start + 0.5 * f.segment_duration(k);
    double* out = yaw.data() + static_cast<std::ptrdiff_t>(k) * count;
    if (mid <= 0.0 || mid >= base.duration()) {  // the base holds its end heading there
      out[0] = base.evaluate(mid <= 0.0 ? 0.0 : base.duration()).yaw;
      continue;
    }
    const int i = base.segment_index(mid);
    to_unit_interval(base.yaw_coefficients(i), count - 1, start - base.segment_start(i), 1.0, out);
  }
  return f.with_yaw(count, std::move(yaw));
}

}  // namespace dyntraj::detail
