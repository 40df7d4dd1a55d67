#include "ccfm/linear/law_linearisation.hpp"

#include "ccfm/numerics/spectrum.hpp"

namespace ccfm {

LinearDde follower_system(const FollowerLoop& loop) {
  const LawPartials& d = loop.d;
  const double T = loop.lag, delayed_speed = d.v - d.dv;
  // State order: [y,] w [, a]. Row "acc" is where the commanded acceleration goes.
  const bool with_y = !loop.neutral_spacing(), with_a = T > 0.0;
  const Eigen::Index y = 0, w = with_y ? 1 : 0, a = w + 1;
  const Eigen::Index n = (with_y ? 1 : 0) + 1 + (with_a ? 1 : 0);
  Eigen::MatrixXd A0 = Eigen::MatrixXd::Zero(n, n), A1 = Eigen::MatrixXd::Zero(n, n);
  if (with_y) A0(y, w) = -1.0;
  // The command, scaled by 1/T into a' when there is a lag, else w' itself.
  const Eigen::Index acc = with_a ? a : w;
  const double scale = with_a ? 1.0 / T : 1.0;
  if (with_a) {
    A0(w, a) = 1.0;
    A0(a, a) = -1.0 / T;
  }
  A0(acc, w) += scale * d.v_now;
  A1(acc, w) = scale * delayed_speed;
  if (with_y) A1(acc, y) = scale * d.s;

  LinearDde sys;
  sys.A0 = A0;
  if (loop.tau == 0.0) {
    sys.A0 += A1;
  } else {
    sys.delays = {loop.tau};
    sys.A = {A1};
  }
  return sys;
}

std::complex<double> characteristic_function(const FollowerLoop& loop, std::complex<double> lambda) {
  const LawPartials& d = loop.d;
  const std::complex<double> E = std::exp(-lambda * loop.tau);
  return (1.0 + loop.lag * lambda) * lambda * lambda - d.v_now * lambda - E * ((d.v - d.dv) * lambda - d.s);
}

std::complex<double> speed_transfer(const FollowerLoop& loop, std::complex<double> lambda) {
  const std::complex<double> E = std::exp(-lambda * loop.tau);
  return E * (loop.d.dv * lambda + loop.d.s) / characteristic_function(loop, lambda);
}

}  // namespace ccfm
