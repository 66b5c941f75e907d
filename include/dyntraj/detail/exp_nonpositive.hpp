#pragma once
/// exp(x) for x ≤ 0, two at a time: the Gaussian modifiers' exp(−x²/2) on the real-time path.
///
/// On x86-64 (SSE2 is baseline there) it is computed in two-wide SSE2 registers: x = k·ln2/32 + r
/// with |r| ≤ ln2/64, exp(x) = 2^⌊k/32⌋ · 2^((k mod 32)/32) · exp(r). 2^(j/32) comes from a table
/// (the double nearest it and the relative rest), exp(r) − 1 from its Taylor polynomial of degree 6
/// (truncation < 4e-18 relative). Everything but the last addition is far below one ulp, so the
/// result is within ~0.55 ulp of exp(x) and within 2 ulp of std::exp. Elsewhere (or with
/// DYNTRAJ_NO_SSE2 defined, to try the portable path on x86-64) it is std::exp.
/// The scalar and the batched form give the same bits, so GaussianModifier::evaluate and
/// GaussianModifierSet::evaluate agree exactly.

#include <cmath>
#include <cstddef>
#include <cstdint>

#if (defined(__x86_64__) || defined(_M_X64)) && !defined(DYNTRAJ_NO_SSE2)
#include <emmintrin.h>
#define DYNTRAJ_EXP_SSE2 1
#endif

namespace dyntraj::detail {

/// Below this exp(x) approaches the subnormal range (exp(−707) ≈ 9.8e−308), where the table
/// scaling no longer holds; the batched form clamps to it, the scalar form calls std::exp there.
inline constexpr double kExpNonpositiveLowest = -707.0;

#ifdef DYNTRAJ_EXP_SSE2

/// 2^(j/32), j = 0..31, rounded to nearest.
alignas(64) inline constexpr double kExp2Table[32] = {
    0x1.0000000000000p+0, 0x1.059b0d3158574p+0, 0x1.0b5586cf9890fp+0, 0x1.11301d0125b51p+0,
    0x1.172b83c7d517bp+0, 0x1.1d4873168b9aap+0, 0x1.2387a6e756238p+0, 0x1.29e9df51fdee1p+0,
    0x1.306fe0a31b715p+0, 0x1.371a7373aa9cbp+0, 0x1.3dea64c123422p+0, 0x1.44e086061892dp+0,
    0x1.4bfdad5362a27p+0, 0x1.5342b569d4f82p+0, 0x1.5ab07dd485429p+0, 0x1.6247eb03a5585p+0,
    0x1.6a09e667f3bcdp+0, 0x1.71f75e8ec5f74p+0, 0x1.7a11473eb0187p+0, 0x1.82589994cce13p+0,
    0x1.8ace5422aa0dbp+0, 0x1.93737b0cdc5e5p+0, 0x1.9c49182a3f090p+0, 0x1.a5503b23e255dp+0,
    0x1.ae89f995ad3adp+0, 0x1.b7f76f2fb5e47p+0, 0x1.c199bdd85529cp+0, 0x1.cb720dcef9069p+0,
    0x1.d5818dcfba487p+0, 0x1.dfc97337b9b5fp+0, 0x1.ea4afa2a490dap+0, 0x1.f50765b6e4540p+0};
/// (2^(j/32) − kExp2Table[j]) / kExp2Table[j]: what the rounded table entry lacks, relatively.
alignas(64) inline constexpr double kExp2TableRest[32] = {0x0.0p+0,
                                                          0x1.cd2523567f613p-55,
                                                          0x1.79aa65d837b6dp-54,
                                                          -0x1.556522a2fbd0ep-54,
                                                          -0x1.01b15eaa59348p-55,
                                                          0x1.aecf73e3a2f60p-54,
                                                          0x1.68efde3a8a894p-54,
                                                          0x1.2f7e16d09ab31p-55,
                                                          0x1.34d754db0abb6p-55,
                                                          -0x1.24aedcc4b5068p-54,
                                                          0x1.59f48a72a4c6dp-55,
                                                          0x1.363ed60c2ac11p-59,
                                                          0x1.690cebb7aafb0p-56,
                                                          -0x1.8dec6bd0f385fp-56,
                                                          0x1.063e1e21c5409p-54,
                                                          -0x1.c33c53bef4da8p-55,
                                                          -0x1.3b3efbf5e2228p-54,
                                                          -0x1.81f647e5a3ecfp-56,
                                                          -0x1.b32dcb94da51dp-56,
                                                          -0x1.369b6f13b3734p-54,
                                                          0x1.db72fc1f0eab4p-55,
                                                          -0x1.da9b88b6c1e29p-58,
                                                          0x1.1affc2b91ce27p-56,
                                                          -0x1.1bbd1d3bcbb15p-54,
                                                          0x1.c1a7792cb3387p-55,
                                                          -0x1.8d6f438ad9334p-57,
                                                          0x1.36eae30af0cb3p-56,
                                                          0x1.76b2c6c921968p-57,
                                                          0x1.4a385a63d07a7p-56,
                                                          -0x1.2d52107b43e1fp-55,
                                                          -0x1.ff7128fd391f0p-55,
                                                          0x1.a64a931d185eep-55};

/// exp of both lanes, each clamped to [kExpNonpositiveLowest, 0] (so any input, NaN included,
/// gives a finite positive result).
[[nodiscard]] inline __m128d exp_nonpositive_pair(__m128d x) noexcept {
  constexpr double kThirtyTwoOverLn2 = 0x1.71547652b82fep+5;
  // ln2/32 in two parts; the first has 36 significant bits, so k·part exactly (|k| < 2^15).
  constexpr double kLn2Over32High = 0x1.62e42fefa0000p-6;
  constexpr double kLn2Over32Low = 0x1.cf79abc9e3b3ap-45;
  // Adding 1.5·2^52 rounds to an integer and leaves it in the low mantissa bits.
  constexpr double kRoundingShift = 0x1.8p52;
  x = _mm_min_pd(_mm_max_pd(x, _mm_set1_pd(kExpNonpositiveLowest)), _mm_setzero_pd());
  const __m128d shifted =
      _mm_add_pd(_mm_mul_pd(x, _mm_set1_pd(kThirtyTwoOverLn2)), _mm_set1_pd(kRoundingShift));
  const __m128d k = _mm_sub_pd(shifted, _mm_set1_pd(kRoundingShift));
  const __m128d r = _mm_sub_pd(_mm_sub_pd(x, _mm_mul_pd(k, _mm_set1_pd(kLn2Over32High))),
                               _mm_mul_pd(k, _mm_set1_pd(kLn2Over32Low)));
  // exp(r) − 1 = r + r²·(1/2 + r/6 + r²/24 + r³/120 + r⁴/720), Horner.
  const __m128d r2 = _mm_mul_pd(r, r);
  __m128d p = _mm_set1_pd(0x1.6c16c16c16c17p-10);
  p = _mm_add_pd(_mm_mul_pd(p, r), _mm_set1_pd(0x1.1111111111111p-7));
  p = _mm_add_pd(_mm_mul_pd(p, r), _mm_set1_pd(0x1.5555555555555p-5));
  p = _mm_add_pd(_mm_mul_pd(p, r), _mm_set1_pd(0x1.5555555555555p-3));
  p = _mm_add_pd(_mm_mul_pd(p, r), _mm_set1_pd(0.5));
  p = _mm_add_pd(_mm_mul_pd(p, r2), r);
  // The shifted value's bits are 0x4338000000000000 + k: j = k mod 32 in the low five, and
  // (bits >> 5) << 52 is ⌊k/32⌋·2^52 modulo 2^64 (the constant part is a multiple of 2^64 there),
  // which added to the table entry's bits scales it by 2^⌊k/32⌋ (≥ 2^−1021: stays normal).
  const __m128i bits = _mm_castpd_si128(shifted);
  const auto j0 = static_cast<std::size_t>(_mm_cvtsi128_si64(bits) & 31);
  const auto j1 = static_cast<std::size_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(bits, bits)) & 31);
  const __m128d table = _mm_loadh_pd(_mm_load_sd(&kExp2Table[j0]), &kExp2Table[j1]);
  const __m128d rest = _mm_loadh_pd(_mm_load_sd(&kExp2TableRest[j0]), &kExp2TableRest[j1]);
  const __m128i exponent = _mm_slli_epi64(_mm_srli_epi64(bits, 5), 52);
  const __m128d scale = _mm_castsi128_pd(_mm_add_epi64(_mm_castpd_si128(table), exponent));
  // 2^(j/32)·(1 + rest)·(1 + p) ≈ scale + scale·(p + rest): the small parts first, one rounding
  // last.
  return _mm_add_pd(scale, _mm_mul_pd(scale, _mm_add_pd(p, rest)));
}

/// exp(x) for every x (std::exp outside [kExpNonpositiveLowest, 0] and for NaN); inside, the same
/// bits as exp_nonpositive(const double*, double*, n).
[[nodiscard]] inline double exp_nonpositive(double x) noexcept {
  if (!(x >= kExpNonpositiveLowest && x <= 0.0)) return std::exp(x);
  return _mm_cvtsd_f64(exp_nonpositive_pair(_mm_set1_pd(x)));
}

/// out[i] = exp(x[i]) for i < n, each x[i] clamped to [kExpNonpositiveLowest, 0].
inline void exp_nonpositive(const double* x, double* out, std::ptrdiff_t n) noexcept {
  std::ptrdiff_t i = 0;
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(out + i, exp_nonpositive_pair(_mm_loadu_pd(x + i)));
  if (i < n) _mm_store_sd(out + i, exp_nonpositive_pair(_mm_set1_pd(x[i])));
}

#else  // portable fallback

[[nodiscard]] inline double exp_nonpositive(double x) noexcept { return std::exp(x); }

inline void exp_nonpositive(const double* x, double* out, std::ptrdiff_t n) noexcept {
  for (std::ptrdiff_t i = 0; i < n; ++i)
    out[i] =
        std::exp(!(x[i] >= kExpNonpositiveLowest) ? kExpNonpositiveLowest : std::fmin(x[i], 0.0));
}

#endif

}  // namespace dyntraj::detail
