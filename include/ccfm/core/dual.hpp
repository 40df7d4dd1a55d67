#pragma once
// A truncated multivariate Taylor number with three nilpotent directions
// (e1^2 = e2^2 = e3^2 = 0): evaluating a function on x + a e1 + b e2 + c e3 gives
// its value, first derivatives along a, b, c, the mixed second derivatives and
// the mixed third derivative D^3 f[a, b, c] exactly, with no finite differences.
#include <array>
#include <cmath>

namespace ccfm {

class Dual3 {
 public:
  // Coefficient of the product of the directions in bitmask k (bit 0 = e1, ...).
  std::array<double, 8> c{};

  Dual3() = default;
  Dual3(double x) { c[0] = x; }  // NOLINT: implicit, like a scalar
  static Dual3 variable(double x, double d1, double d2, double d3) {
    Dual3 r(x);
    r.c[1] = d1;
    r.c[2] = d2;
    r.c[4] = d3;
    return r;
  }
  double value() const { return c[0]; }
  double operator[](int k) const { return c[static_cast<std::size_t>(k)]; }

  friend Dual3 operator+(const Dual3& a, const Dual3& b) {
    Dual3 r;
    for (int k = 0; k < 8; ++k) r.c[k] = a.c[k] + b.c[k];
    return r;
  }
  friend Dual3 operator-(const Dual3& a, const Dual3& b) {
    Dual3 r;
    for (int k = 0; k < 8; ++k) r.c[k] = a.c[k] - b.c[k];
    return r;
  }
  friend Dual3 operator-(const Dual3& a) {
    Dual3 r;
    for (int k = 0; k < 8; ++k) r.c[k] = -a.c[k];
    return r;
  }
  bool is_constant() const {
    return c[1] == 0.0 && c[2] == 0.0 && c[3] == 0.0 && c[4] == 0.0 && c[5] == 0.0 && c[6] == 0.0 && c[7] == 0.0;
  }
  friend Dual3 operator*(const Dual3& a, const Dual3& b) {
    // A constant factor (a number promoted, as an expression's constants and a
    // law's parameters are) only scales the other: the sums below less their
    // zero terms, so the same numbers for a fraction of the work.
    if (b.is_constant()) return a.scaled(b.c[0]);
    if (a.is_constant()) return b.scaled(a.c[0]);
    Dual3 r;
    for (int s = 0; s < 8; ++s)
      for (int t = s;; t = (t - 1) & s) {  // every subset t of s
        r.c[s] += a.c[t] * b.c[s ^ t];
        if (t == 0) break;
      }
    return r;
  }
  /// g(x) from g and its first three derivatives at x's value: g0 + g1 n +
  /// g2 n^2 / 2 + g3 n^3 / 6 with n = x - x's value. n^2 has only the
  /// coefficients of two or three directions and n^3 only that of all three;
  /// written out, these are the products' nonzero terms in their order.
  static Dual3 apply(const Dual3& x, double g0, double g1, double g2, double g3) {
    const auto& n = x.c;
    const double s3 = n[2] * n[1] + n[1] * n[2], s5 = n[4] * n[1] + n[1] * n[4], s6 = n[4] * n[2] + n[2] * n[4];
    const double s7 = n[6] * n[1] + n[5] * n[2] + n[4] * n[3] + n[3] * n[4] + n[2] * n[5] + n[1] * n[6];
    const double t7 = s6 * n[1] + s5 * n[2] + s3 * n[4];  // n^3's one coefficient
    const double h2 = g2 / 2.0, h3 = g3 / 6.0;
    Dual3 r;
    r.c = {g0,        g1 * n[1],           g1 * n[2],           g1 * n[3] + h2 * s3,
           g1 * n[4], g1 * n[5] + h2 * s5, g1 * n[6] + h2 * s6, (g1 * n[7] + h2 * s7) + h3 * t7};
    return r;
  }
  friend Dual3 operator/(const Dual3& a, const Dual3& b) {
    const double x = b.c[0];
    return a * apply(b, 1 / x, -1 / (x * x), 2 / (x * x * x), -6 / (x * x * x * x));
  }
  Dual3& operator+=(const Dual3& b) { return *this = *this + b; }
  Dual3& operator-=(const Dual3& b) { return *this = *this - b; }
  Dual3& operator*=(const Dual3& b) { return *this = *this * b; }

 private:
  Dual3 scaled(double k) const {
    Dual3 r;
    for (int i = 0; i < 8; ++i) r.c[i] = c[i] * k;
    return r;
  }
};

inline Dual3 pow(const Dual3& x, double e) {
  const double v = x.value();
  return Dual3::apply(x, std::pow(v, e), e * std::pow(v, e - 1), e * (e - 1) * std::pow(v, e - 2),
                      e * (e - 1) * (e - 2) * std::pow(v, e - 3));
}
inline Dual3 log(const Dual3& x) {
  const double v = x.value();
  return Dual3::apply(x, std::log(v), 1 / v, -1 / (v * v), 2 / (v * v * v));
}
inline Dual3 exp(const Dual3& x) {
  const double e = std::exp(x.value());
  return Dual3::apply(x, e, e, e, e);
}
inline Dual3 tanh(const Dual3& x) {
  const double t = std::tanh(x.value()), d = 1 - t * t;  // tanh' = 1 - tanh^2
  return Dual3::apply(x, t, d, -2 * t * d, -2 * d * (1 - 3 * t * t));
}

}  // namespace ccfm
