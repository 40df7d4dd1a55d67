#pragma once
// An arithmetic expression typed by a user (a custom car-following law),
// compiled once to postfix code and evaluated on doubles or on dual numbers,
// so that the analyses differentiate it exactly. Grammar: numbers, variables
// (named at compile time), + - * / ^ (right-associative, above unary minus:
// -x^2 = -(x^2)), parentheses, and tanh exp log sqrt abs min max pow.
#include <cmath>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ccfm/core/dual.hpp"
#include "ccfm/core/error.hpp"

namespace ccfm {

/// A syntax error or an unknown name: the 1-based column in the expression and what is wrong.
class ExpressionError : public InputError {
 public:
  ExpressionError(std::size_t column, const std::string& what)
      : InputError("column " + std::to_string(column) + ": " + what), column_(column), detail_(what) {}
  std::size_t column() const noexcept { return column_; }
  const std::string& detail() const noexcept { return detail_; }

 private:
  std::size_t column_;
  std::string detail_;
};

class Expression {
 public:
  /// The empty expression (evaluates to 0).
  Expression() = default;
  /// Compiles `text`; variable i is `variables[i]`. ExpressionError on a syntax
  /// error or a name that is neither a variable nor a function (listing the known ones).
  Expression(std::string_view text, const std::vector<std::string>& variables);

  const std::string& text() const noexcept { return text_; }
  /// Whether the expression reads variable i.
  bool uses(std::size_t i) const noexcept {
    for (const Instr& c : code_)
      if (c.op == Op::Var && c.index == i) return true;
    return false;
  }

  /// Its value with variable i = x[i].
  template <class T>
  T evaluate(const T* x) const;

  /// Its values at n points: variable i < columns.size() is columns[i][j] at
  /// point j, variable i >= columns.size() is scalars[i - columns.size()] at
  /// every point. Each instruction runs over a block of points at a time, so
  /// its dispatch is paid once per block; every point's operations are
  /// evaluate's, so the values are its bits.
  void evaluate_many(std::size_t n, std::span<const double* const> columns, const double* scalars, double* out) const;

 private:
  enum class Op : unsigned char { Const, Var, Add, Sub, Mul, Div, Pow, Neg, Tanh, Exp, Log, Sqrt, Abs, Min, Max };
  struct Instr {
    Op op;
    std::size_t index;  // Var
    double value;       // Const
  };
  friend struct ExpressionParser;
  std::string text_;
  std::vector<Instr> code_;
  std::size_t depth_ = 0;  // the evaluation stack's largest size
};

namespace detail {
inline double pow_of(double a, double b) { return std::pow(a, b); }
inline Dual3 pow_of(const Dual3& a, const Dual3& b) {
  // A constant exponent keeps a negative base (x^2 of a negative x); else e^{b log a}.
  bool constant = true;
  for (int k = 1; k < 8; ++k) constant = constant && b[k] == 0.0;
  return constant ? pow(a, b.value()) : exp(b * log(a));
}
inline double abs_of(double a) { return std::abs(a); }
inline Dual3 abs_of(const Dual3& a) { return a.value() < 0 ? -a : a; }
inline double sqrt_of(double a) { return std::sqrt(a); }
inline Dual3 sqrt_of(const Dual3& a) { return pow(a, 0.5); }
inline double value_of(double a) { return a; }
inline double value_of(const Dual3& a) { return a.value(); }
}  // namespace detail

template <class T>
T Expression::evaluate(const T* x) const {
  using std::exp, std::log, std::tanh;
  T stack[64];
  std::size_t n = 0;
  for (const Instr& in : code_) {
    switch (in.op) {
      case Op::Const: stack[n++] = T(in.value); break;
      case Op::Var: stack[n++] = x[in.index]; break;
      case Op::Neg: stack[n - 1] = -stack[n - 1]; break;
      case Op::Tanh: stack[n - 1] = tanh(stack[n - 1]); break;
      case Op::Exp: stack[n - 1] = exp(stack[n - 1]); break;
      case Op::Log: stack[n - 1] = log(stack[n - 1]); break;
      case Op::Sqrt: stack[n - 1] = detail::sqrt_of(stack[n - 1]); break;
      case Op::Abs: stack[n - 1] = detail::abs_of(stack[n - 1]); break;
      default: {
        const T b = stack[--n];
        T& a = stack[n - 1];
        switch (in.op) {
          case Op::Add: a = a + b; break;
          case Op::Sub: a = a - b; break;
          case Op::Mul: a = a * b; break;
          case Op::Div: a = a / b; break;
          case Op::Pow: a = detail::pow_of(a, b); break;
          case Op::Min: a = detail::value_of(b) < detail::value_of(a) ? b : a; break;
          case Op::Max: a = detail::value_of(b) > detail::value_of(a) ? b : a; break;
          default: break;
        }
      }
    }
  }
  return n ? stack[0] : T(0.0);
}

}  // namespace ccfm
