// The simulator's law kernels (law.hpp's LawKernel) against the laws' own
// acceleration, and the vectorisable tanh and exp they use against glibc's.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "ccfm/core/vector_math.hpp"
#include "ccfm/model/laws/registry.hpp"

using namespace ccfm;

// e^y = num / den on [-40, 0] within 4 ulp of glibc's (both within 2 of the
// truth: the Pade approximant's error is below 2e-19 and its two parts, each
// near 1, are rounded a few times on the way, then divided once here). tanh
// folds the quotient into its own division; this checks the quotient itself.
TEST(VectorMath, ExpQuotientMatchesGlibcToAFewUlp) {
  const auto exp_of = [](double y) {
    const auto e = detail::exp_quotient(y);
    return e.num / e.den;
  };
  double worst = 0;
  for (int k = 0; k <= 400000; ++k) {
    const double y = -40.0 * k / 400000;
    const double e = std::exp(y);
    worst = std::max(worst, std::abs(exp_of(y) - e) / (e * std::numeric_limits<double>::epsilon()));
  }
  EXPECT_LE(worst, 4.0);
  EXPECT_EQ(exp_of(0.0), 1.0);
}

// tanh within 6e-16 absolute: e^{-2|x|} = n / d with n and d within a few
// ulp, through 1 - 2n / (d + n), whose slope in t = n / d is at most 2 in
// magnitude, plus the quotient's and the difference's own rounding. Odd exactly; +-1 at and past 20; NaN stays NaN.
TEST(VectorMath, TanhMatchesGlibcInAbsoluteTerms) {
  double worst = 0;
  for (int k = -500000; k <= 500000; ++k) {
    const double x = 25.0 * k / 500000;
    worst = std::max(worst, std::abs(tanh_vectorisable(x) - std::tanh(x)));
    ASSERT_EQ(tanh_vectorisable(-x), -tanh_vectorisable(x));
  }
  EXPECT_LE(worst, 6e-16);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int k = 0; k < 100000; ++k) {
    const double x = u(rng);
    EXPECT_LE(std::abs(tanh_vectorisable(x) - std::tanh(x)), 6e-16) << x;
  }
  EXPECT_EQ(tanh_vectorisable(0.0), 0.0);
  EXPECT_EQ(tanh_vectorisable(20.0), 1.0);
  EXPECT_EQ(tanh_vectorisable(1e300), 1.0);
  EXPECT_EQ(tanh_vectorisable(-std::numeric_limits<double>::infinity()), -1.0);
  EXPECT_TRUE(std::isnan(tanh_vectorisable(std::numeric_limits<double>::quiet_NaN())));
}

namespace {
// The kernel of every follower of `law` against law.acceleration on random
// inputs around the law's operating points; `tol` relative to the terms' size.
template <class L>
void expect_kernel_matches(const L& law, const std::vector<typename L::Params>& drivers, double tol) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> s(2.0, 80.0), v(0.0, 32.0), dv(-5.0, 5.0);
  for (const auto& p : drivers) {
    const LawKernel<L> k(law, p);
    for (int n = 0; n < 20000; ++n) {
      const LawInputs<double> x{s(rng), v(rng), dv(rng), v(rng)};
      const double a = law.acceleration(p, x), b = k(x);
      ASSERT_LE(std::abs(a - b), tol * (1 + std::abs(a))) << L::kName << " s " << x.s << " v " << x.v;
    }
  }
}
}  // namespace

// ACC and the custom law have no kernel of their own: the generic one calls
// acceleration, bit for bit. OVM and FVDM differ by tanh's 6e-16 times
// alpha v_max / 2 (under 1e-14 here); IDM by (v / v0)^4 as two squarings
// against pow (2 ulp) and the same divisions.
TEST(LawKernel, EveryBuiltInLawsKernelIsItsAcceleration) {
  expect_kernel_matches(laws::Acc{}, {{0.2, 0.6, 4.0, 1.4}, {0.3, 0.0, 2.0, 0.8}}, 0.0);
  expect_kernel_matches(laws::Ovm{}, {{2.0, 33.0, 25.0, 10.0}, {1.0, 16.8, 10.45, 5.0}}, 2e-14);
  expect_kernel_matches(laws::Fvdm{}, {{1.0, 33.0, 25.0, 10.0, 0.5}, {0.8, 30.0, 20.0, 1.0, 0.3}}, 2e-14);
  expect_kernel_matches(laws::Idm{},
                        {{1.2, 1.8, 30.0, 1.2, 3.0, 4.0},
                         {1.0, 1.5, 33.0, 1.5, 2.0, 3.5},
                         {1.0, 1.5, 33.0, 1.5, 2.0, 2.0},
                         {1.0, 1.5, 33.0, 1.5, 2.0, 1.0}},
                        1e-14);
  const laws::Custom custom("k1*(s - s0 - th*v) + k2*dv + c*tanh(s/8)",
                            {{"k1", 0.2}, {"k2", 0.6}, {"s0", 4.0}, {"th", 1.4}, {"c", 0.1}});
  laws::Custom::Params p{};
  p.p0 = 0.2;
  p.p1 = 0.6;
  p.p2 = 4.0;
  p.p3 = 1.4;
  p.p4 = 0.1;
  expect_kernel_matches(custom, {p}, 0.0);
}

// The custom law's kernel at many points at once (the wavefront's chunks)
// against one point at a time: every operation of the language, block
// boundaries crossed (n = 100 over blocks of 32), the same bits.
TEST(LawKernel, ACustomLawAtManyPointsIsItsValueAtEach) {
  const laws::Custom law(
      "-k1*(s - s0)^2/s + k2*dv*exp(-abs(dv)) + tanh(v_now/v) - log(s)*sqrt(v) + min(dv, 0.5) "
      "- max(v, v_now)/k3 + pow(s, 0.3)",
      {{"k1", 0.2}, {"k2", 0.6}, {"s0", 4.0}, {"k3", 7.0}});
  laws::Custom::Params p{};
  p.p0 = 0.2;
  p.p1 = 0.6;
  p.p2 = 4.0;
  p.p3 = 7.0;
  const laws::Custom::Kernel k(law, p);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> s(2.0, 80.0), v(0.5, 32.0), dv(-5.0, 5.0);
  constexpr std::size_t n = 100;
  std::vector<double> S(n), Vv(n), DV(n), VN(n), out(n);
  for (std::size_t j = 0; j < n; ++j) S[j] = s(rng), Vv[j] = v(rng), DV[j] = dv(rng), VN[j] = v(rng);
  k.many(n, S.data(), Vv.data(), DV.data(), VN.data(), out.data());
  for (std::size_t j = 0; j < n; ++j) {
    const double one = k(LawInputs<double>{S[j], Vv[j], DV[j], VN[j]});
    ASSERT_TRUE(std::isfinite(one));
    EXPECT_EQ(out[j], one) << j;
    EXPECT_EQ(one, law.acceleration(p, LawInputs<double>{S[j], Vv[j], DV[j], VN[j]}));
  }
}
