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

}  // namespace ccfm
