#pragma once
// Shared by the simulator tests: scenarios from a few parameters, and an
// observer that keeps every step's end state of the vehicles asked for.
#include <string>
#include <vector>

#include "ccfm/io/scenario.hpp"
#include "ccfm/sim/simulate.hpp"

namespace ccfm::test {

struct Trace : Observer {
  std::vector<double> t;
  std::vector<std::vector<double>> x, u;  // [vehicle][k], vehicle 0 = leader
  explicit Trace(std::size_t vehicles) : x(vehicles), u(vehicles) {}
  void record(double tt, const double* xs, const double* us) {
    t.push_back(tt);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i].push_back(xs[i]);
      u[i].push_back(us[i]);
    }
  }
  void start(const StepData& s) override { record(s.t1, s.x1, s.u1); }
  void step(const StepData& s) override { record(s.t1, s.x1, s.u1); }
  double v(std::size_t i, std::size_t k) const { return u[i - 1][k] - u[i][k]; }
  double headway(std::size_t i, std::size_t k) const { return x[i - 1][k] - x[i][k]; }
};

inline Scenario make_scenario(const std::string& body) { return parse_scenario(body, "<test>"); }

// One follower behind a constant-speed leader, with a speed perturbation.
inline std::string single_follower(double alpha, double tau, double m, double l, double dv, double duration,
                                   double step, const std::string& method = "rk4", double kappa = 1.0) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "m = %.17g\nl = %.17g\nkappa = %.17g\n[leader]\nspeed = 10.0\n[[vehicle]]\nalpha = %.17g\ntau = %.17g\n"
                "headway = 20.0\n[simulation]\nduration = %.17g\nstep = %.17g\nmethod = \"%s\"\n"
                "tolerance = 1e-10\nperturbation = { vehicle = 1, speed = %.17g }\n",
                m, l, kappa, alpha, tau, duration, step, method.c_str(), dv);
  return buf;
}

}  // namespace ccfm::test
