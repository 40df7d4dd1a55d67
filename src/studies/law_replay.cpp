// A follower under any law of the registry, replayed behind its observed
// leader: what `calibrate --law` compares with a record. Classical RK4 on
// x' = u, u' = f(s, v, dv at t - tau; v_now = u(t)): the delayed inputs are the
// same at a step's two half-stages, v_now is each stage's own, so a law
// without v_now takes the same steps as the GHR replay's rk4_known.
#include <cmath>

#include "ccfm/core/error.hpp"
#include "ccfm/studies/replay.hpp"
#include "studies/replay_rows.hpp"

namespace ccfm {

namespace {

template <Law L>
Replay replay_with(const ObservedPair& pair, const L& law, const typename L::Params& p, double tau,
                   const ReplaySettings& s) {
  const double h = s.step;
  const std::vector<double>& t = pair.time;
  detail::check_replay_window(t, tau, s);
  const detail::ObservedLeader leader(pair);
  detail::ReplayRows rows(pair, s);
  std::size_t hint_lead = 0;
  Replay r;
  // The inputs at q = time - tau (spacing, own speed, relative speed), or a breakdown.
  struct Delayed {
    double s, v, dv;
  };
  auto delayed = [&](double q, std::size_t newest) -> Delayed {
    const auto [xl, ul] = leader.at(q, hint_lead);
    const auto [xf, uf] = rows.at(q, newest);
    const double gap = xl - xf;
    if (!(gap > 0.0) && r.ok) {
      r.ok = false;
      r.failure = "spacing " + format_number(gap) + " m <= 0 at t = " + format_number(q) + " s";
    }
    return {gap, uf, ul - uf};
  };
  auto accel = [&](const Delayed& d, double v_now, double when) {
    const double a = law.acceleration(p, LawInputs<double>{d.s, d.v, d.dv, v_now});
    if (!std::isfinite(a) && r.ok) {
      r.ok = false;
      r.failure = "non-finite acceleration at t = " + format_number(when) + " s";
    }
    return a;
  };

  const auto start_state = rows.start_state();
  rows.X[0] = start_state.first + s.dx0;
  rows.U[0] = start_state.second + s.du0;
  Delayed d0 = delayed(s.start - tau, 0);
  rows.A[0] = accel(d0, rows.U[0], s.start);
  std::size_t done = 0;
  for (std::size_t j = 0; j < rows.steps() && r.ok; ++j) {
    const double tj = s.start + static_cast<double>(j) * h;
    const double Uj = rows.U[j];
    const Delayed dh = delayed(tj + 0.5 * h - tau, j), d1 = delayed(tj + h - tau, j);
    if (!r.ok) break;
    const double k1 = rows.A[j];
    const double u2 = Uj + 0.5 * h * k1, k2 = accel(dh, u2, tj + 0.5 * h);
    const double u3 = Uj + 0.5 * h * k2, k3 = accel(dh, u3, tj + 0.5 * h);
    const double u4 = Uj + h * k3, k4 = accel(d1, u4, tj + h);
    if (!r.ok) break;
    const double x = rows.X[j] + h / 6.0 * (Uj + 2.0 * u2 + 2.0 * u3 + u4);
    const double u = Uj + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    const double a = accel(d1, u, tj + h);
    if (!r.ok || !std::isfinite(x) || !std::isfinite(u)) {
      if (r.ok) r.ok = false, r.failure = "non-finite state at t = " + format_number(tj + h) + " s";
      break;
    }
    rows.X[j + 1] = x, rows.U[j + 1] = u, rows.A[j + 1] = a;
    done = j + 1;
  }
  rows.sample(t, done, r);
  return r;
}

}  // namespace

Replay replay_follower(const ObservedPair& pair, const OtherLaw& law, std::span<const double> values, double tau,
                       const ReplaySettings& settings) {
  return std::visit(
      [&](const auto& lf) {
        const auto table = lf.law.parameters();
        if (values.size() != table.size())
          throw InputError("replay: " + std::to_string(values.size()) + " parameter values for law " +
                           std::string(lf.law.kName) + ", which has " + std::to_string(table.size()));
        typename std::decay_t<decltype(lf)>::law_type::Params p{};
        for (std::size_t k = 0; k < table.size(); ++k) p.*(table[k].member) = values[k];
        return replay_with(pair, lf.law, p, tau, settings);
      },
      law);
}

}  // namespace ccfm
