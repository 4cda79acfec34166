#pragma once
// Four-lane double arithmetic for the panel kernel (engine/aerothermo.cpp), with the two special functions
// it needs: exp of a non-positive argument and erfc(-a) given exp(-a^2). GCC vector extensions: the same
// source compiles to SSE2 pairs or AVX2 quads, and since every lane operation is one IEEE operation (no
// fused multiply-add: breakup_fp builds with -ffp-contract=off, and the kernel's AVX2 clone does not
// enable FMA), both give the same bits.
//
// Error bounds (relative to the exact function; tests/engine/lane_math_test.cpp checks them against 40-digit
// values and against the C library on a dense grid):
// - exp_nonpositive(x), -708 <= x <= 0: r = x - k ln2 (Cody-Waite, |r| <= ln2/2 + 1e-16), then the
//   degree-13 Taylor polynomial of e^r by Estrin's scheme: truncation |r|^14/14! e^|r| < 6e-18; with the
//   rounding of the reduction and of the polynomial, within 2 ulp (4.4e-16; largest measured 4.3e-16).
//   x < -708 gives 0 (exp(-708) = 3.3e-308).
// - erfc_negated(a, e) = erfc(-a) for e = exp(-a^2): erfc(x) = exp(-x^2) erfcx(x) with x = |a| and
//   erfc(-a) = 2 - erfc(|a|) for a > 0. erfcx(x) = 2K/(x+K) w(t), t = (x-K)/(x+K), K = 4, maps [0, inf)
//   onto [-1, 1); w is smooth there and lies in [0.071, 0.5]. w's Chebyshev series (computed with mpmath at
//   50 digits, 200 nodes) cut after 23 terms leaves at most 5.2e-18 (the sum of the dropped |c_k|), and in
//   monomials sum |a_k| = 0.50, so rounding in the polynomial stays within a few eps 0.50 / 0.071. Bound:
//   1e-15 (1 + a^2) relative (largest measured: 6.8e-16 (1 + a^2)), the a^2 term being e's: exp(-fl(a^2))
//   inherits the rounding of a^2, a^2 eps / 2 relative, which matters only where erfc(-a) < 1e-30.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // 32-byte vectors by value: the functions are always inlined
#endif

namespace breakup::engine {

inline constexpr std::size_t lane_count = 4;
using Lanes = double __attribute__((vector_size(32)));
using LaneMask = std::int64_t __attribute__((vector_size(32)));  // -1 (all bits) true, 0 false

[[gnu::always_inline]] inline Lanes broadcast(double v) {
  return Lanes{v, v, v, v};
}
[[gnu::always_inline]] inline Lanes select(LaneMask m, Lanes yes, Lanes no) {
  return m ? yes : no;
}
[[gnu::always_inline]] inline Lanes lane_max(Lanes a, Lanes b) {
  return a > b ? a : b;
}
/// Whether no lane is set.
[[gnu::always_inline]] inline bool none(LaneMask m) {
  return ((m[0] | m[1]) | (m[2] | m[3])) == 0;
}
/// The lanes' sum in a fixed order, ((0 + 1) + (2 + 3)), whatever the instruction set.
[[gnu::always_inline]] inline double lane_sum(Lanes v) {
  return (v[0] + v[1]) + (v[2] + v[3]);
}
[[gnu::always_inline]] inline double lane_max(Lanes v) {
  const double a = v[0] > v[1] ? v[0] : v[1];
  const double b = v[2] > v[3] ? v[2] : v[3];
  return a > b ? a : b;
}

/// sum_{k < Count} c[First + k] t^k by Estrin's scheme: split at the largest power of two m below Count,
/// P = P_low(t) + t^m P_high(t), recursively; `powers` holds t, t^2, t^4, ... The dependency chain is about
/// 2 log2(Count) operations deep instead of Horner's 2 Count, so the lanes' polynomials overlap with the
/// rest of a panel's work.
template <std::size_t First, std::size_t Count, std::size_t N>
[[gnu::always_inline]] inline Lanes estrin(const std::array<Lanes, 5>& powers,
                                           const std::array<double, N>& c) {
  static_assert(Count >= 1 && First + Count <= N && Count <= 32);
  if constexpr (Count == 1) {
    return broadcast(c[First]);
  } else {
    constexpr std::size_t half = std::bit_floor(Count - 1);
    constexpr std::size_t level = static_cast<std::size_t>(std::countr_zero(half));
    return estrin<First, half>(powers, c) + estrin<First + half, Count - half>(powers, c) * powers[level];
  }
}

/// sum_k c[k] t^k (Estrin's scheme, above).
template <std::size_t N>
[[gnu::always_inline]] inline Lanes polynomial(Lanes t, const std::array<double, N>& c) {
  std::array<Lanes, 5> powers{t};
  for (std::size_t j = 1; j < powers.size(); ++j) powers[j] = powers[j - 1] * powers[j - 1];
  return estrin<0, N>(powers, c);
}

/// e^x for x <= 0 (see the header comment for the bound); 0 below -708.
[[gnu::always_inline]] inline Lanes exp_nonpositive(Lanes x) {
  constexpr double log2_e = 1.4426950408889634074;
  constexpr double ln2_high = 6.93147180369123816490e-01;  // 32 significant bits: k ln2_high is exact
  constexpr double ln2_low = 1.90821492927058770002e-10;
  constexpr double round_shift = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
  constexpr double lowest = -708.0;
  constexpr double factorials[] = {1.0,       1.0,        2.0,         6.0,         24.0,
                                   120.0,     720.0,      5040.0,      40320.0,     362880.0,
                                   3628800.0, 39916800.0, 479001600.0, 6227020800.0};  // 0! .. 13!, exact
  const LaneMask underflow = x < lowest;
  const Lanes xc = select(underflow, broadcast(lowest), x);
  const Lanes shifted = xc * log2_e + round_shift;
  const Lanes k = shifted - round_shift;
  const Lanes r = (xc - k * ln2_high) - k * ln2_low;
  constexpr std::array<double, 14> inverse_factorials = [&] {
    std::array<double, 14> v{};
    for (std::size_t j = 0; j < v.size(); ++j) v[j] = 1.0 / factorials[j];
    return v;
  }();
  const Lanes p = polynomial(r, inverse_factorials);
  // 2^k from k's integer in the low bits of `shifted`: (k + 1023) << 52, k >= -1022 here.
  const LaneMask k_bits = std::bit_cast<LaneMask>(shifted) - std::bit_cast<LaneMask>(broadcast(round_shift));
  const LaneMask scale_bits = (k_bits + 1023) << 52;
  const Lanes result = p * std::bit_cast<Lanes>(scale_bits);
  return select(underflow, broadcast(0.0), result);
}

/// erfc(-a) for e = exp(-a^2) (see the header comment for the bound).
[[gnu::always_inline]] inline Lanes erfc_negated(Lanes a, Lanes e) {
  constexpr double k = 4.0;
  constexpr std::array<double, 23> w_coefficients = {
      0.13699945762506138,     -0.1220685911351103,    0.09665108778315383,     -0.0676067289141497,
      0.04135644848478948,     -0.02175136715511154,   0.009547689362963852,    -0.003296256666147628,
      0.000764006963548299,    -3.511986699239001e-05, -5.6881621457116006e-05, 2.2101635082005086e-05,
      -4.542754768683714e-07,  -2.357684172372669e-06, 5.865479892193299e-07,   1.7811830216630877e-07,
      -1.0545645150702242e-07, -9.496124160836878e-09, 1.5316102588306564e-08,  1.0297801070184502e-10,
      -1.90941111248831e-09,   3.318068135435021e-11,  1.5092270742581906e-10};
  const Lanes x = select(a < 0.0, -a, a);
  const Lanes d = 1.0 / (x + k);
  const Lanes t = (x - k) * d;
  const Lanes w = polynomial(t, w_coefficients);
  const Lanes erfc_x = (2.0 * k) * d * w * e;
  return select(a > 0.0, 2.0 - erfc_x, erfc_x);
}

/// One value through the lane functions (lane 0), for the few scalar uses that must agree with a panel.
[[gnu::always_inline]] inline double exp_nonpositive(double x) {
  return exp_nonpositive(broadcast(x))[0];
}
[[gnu::always_inline]] inline double erfc_negated(double a, double e) {
  return erfc_negated(broadcast(a), broadcast(e))[0];
}

}  // namespace breakup::engine

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
