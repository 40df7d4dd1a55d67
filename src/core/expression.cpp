#include "ccfm/core/expression.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>

#include "core/charconv.hpp"

namespace ccfm {

namespace {
struct Function {
  std::string_view name;
  int arity;
};
constexpr Function kFunctions[] = {{"tanh", 1}, {"exp", 1}, {"log", 1}, {"sqrt", 1},
                                   {"abs", 1},  {"min", 2}, {"max", 2}, {"pow", 2}};
}  // namespace

// Recursive descent over the text, emitting postfix code as it goes.
struct ExpressionParser {
  using Op = Expression::Op;
  std::string_view s;
  const std::vector<std::string>& vars;
  Expression& out;
  std::size_t i = 0, depth = 0;

  [[noreturn]] void fail(std::size_t at, const std::string& what) const { throw ExpressionError(at + 1, what); }
  void skip() {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  }
  bool eat(char c) {
    skip();
    if (i < s.size() && s[i] == c) return ++i, true;
    return false;
  }
  void emit(Op op, std::size_t index = 0, double value = 0.0) {
    out.code_.push_back({op, index, value});
    const bool pushes = op == Op::Const || op == Op::Var;
    const bool pops = op == Op::Add || op == Op::Sub || op == Op::Mul || op == Op::Div || op == Op::Pow ||
                      op == Op::Min || op == Op::Max;
    depth += pushes ? 1 : 0;
    depth -= pops ? 1 : 0;
    out.depth_ = std::max(out.depth_, depth);
    if (out.depth_ > 60) fail(i, "too deeply nested (at most 60 pending values)");
  }
  std::string known() const {
    std::string k;
    for (const auto& v : vars) k += (k.empty() ? "" : ", ") + v;
    for (const auto& f : kFunctions) k += ", " + std::string(f.name) + "()";
    return k;
  }

  void expr() {
    term();
    for (;;) {
      if (eat('+'))
        term(), emit(Op::Add);
      else if (eat('-'))
        term(), emit(Op::Sub);
      else
        return;
    }
  }
  void term() {
    unary();
    for (;;) {
      if (eat('*'))
        unary(), emit(Op::Mul);
      else if (eat('/'))
        unary(), emit(Op::Div);
      else
        return;
    }
  }
  void unary() {
    if (eat('-')) return unary(), emit(Op::Neg);
    if (eat('+')) return unary();
    power();
  }
  void power() {
    primary();
    if (eat('^')) unary(), emit(Op::Pow);
  }
  void primary() {
    skip();
    if (i >= s.size()) fail(i, "expected a number, a name or '(' here, found the end");
    const char c = s[i];
    if (c == '(') {
      const std::size_t open = i++;
      expr();
      if (!eat(')')) fail(open, "this '(' is not closed");
      return;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      double x = 0;
      const auto [ptr, ec] = detail::parse_double(s.data() + i, s.data() + s.size(), x);
      if (ec != std::errc() || !std::isfinite(x)) fail(i, "not a number");
      i = static_cast<std::size_t>(ptr - s.data());
      return emit(Op::Const, 0, x);
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t at = i;
      while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) ++i;
      const std::string name(s.substr(at, i - at));
      skip();
      if (i < s.size() && s[i] == '(') {
        const auto f = std::find_if(std::begin(kFunctions), std::end(kFunctions),
                                    [&](const Function& fn) { return fn.name == name; });
        if (f == std::end(kFunctions)) fail(at, "unknown function \"" + name + "\" (known: " + known() + ")");
        ++i;
        expr();
        for (int k = 1; k < f->arity; ++k)
          if (eat(','))
            expr();
          else
            fail(i, name + "() takes " + std::to_string(f->arity) + " arguments");
        if (!eat(')'))
          fail(i, name + "() takes " + std::to_string(f->arity) + " argument" + (f->arity > 1 ? "s" : "") +
                      ": expected ')'");
        static constexpr Op ops[] = {Op::Tanh, Op::Exp, Op::Log, Op::Sqrt, Op::Abs, Op::Min, Op::Max, Op::Pow};
        return emit(ops[f - std::begin(kFunctions)]);
      }
      const auto v = std::find(vars.begin(), vars.end(), name);
      if (v == vars.end()) fail(at, "unknown name \"" + name + "\" (known: " + known() + ")");
      return emit(Op::Var, static_cast<std::size_t>(v - vars.begin()));
    }
    fail(i, std::string("unexpected '") + c + "'");
  }
};

Expression::Expression(std::string_view text, const std::vector<std::string>& variables) : text_(text) {
  ExpressionParser p{text, variables, *this};
  p.skip();
  if (p.i == text.size()) throw ExpressionError(1, "empty expression");
  p.expr();
  p.skip();
  if (p.i != text.size()) p.fail(p.i, std::string("unexpected '") + text[p.i] + "' after a complete expression");
}

void Expression::evaluate_many(std::size_t n, std::span<const double* const> columns, const double* scalars,
                               double* out) const {
  constexpr std::size_t B = 32;  // points per block: the stack of blocks stays in L1
  double stack[64][B];
  for (std::size_t j0 = 0; j0 < n; j0 += B) {
    const std::size_t m = std::min(B, n - j0);
    std::size_t top = 0;
    for (const Instr& in : code_) {
      double* a = top ? stack[top - 1] : nullptr;
      auto unary = [&](auto f) {
        for (std::size_t k = 0; k < m; ++k) a[k] = f(a[k]);
      };
      auto binary = [&](auto f) {
        const double* b = stack[--top];
        a = stack[top - 1];
        for (std::size_t k = 0; k < m; ++k) a[k] = f(a[k], b[k]);
      };
      switch (in.op) {
        case Op::Const: std::fill_n(stack[top++], m, in.value); break;
        case Op::Var:
          if (in.index < columns.size())
            std::copy_n(columns[in.index] + j0, m, stack[top++]);
          else
            std::fill_n(stack[top++], m, scalars[in.index - columns.size()]);
          break;
        case Op::Neg: unary([](double x) { return -x; }); break;
        case Op::Tanh: unary([](double x) { return std::tanh(x); }); break;
        case Op::Exp: unary([](double x) { return std::exp(x); }); break;
        case Op::Log: unary([](double x) { return std::log(x); }); break;
        case Op::Sqrt: unary([](double x) { return detail::sqrt_of(x); }); break;
        case Op::Abs: unary([](double x) { return detail::abs_of(x); }); break;
        case Op::Add: binary([](double x, double y) { return x + y; }); break;
        case Op::Sub: binary([](double x, double y) { return x - y; }); break;
        case Op::Mul: binary([](double x, double y) { return x * y; }); break;
        case Op::Div: binary([](double x, double y) { return x / y; }); break;
        case Op::Pow: binary([](double x, double y) { return detail::pow_of(x, y); }); break;
        case Op::Min: binary([](double x, double y) { return y < x ? y : x; }); break;
        case Op::Max: binary([](double x, double y) { return y > x ? y : x; }); break;
      }
    }
    if (top)
      std::copy_n(stack[0], m, out + j0);
    else
      std::fill_n(out + j0, m, 0.0);
  }
}

}  // namespace ccfm
