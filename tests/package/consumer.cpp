#include <ccfm/io/scenario.hpp>
#include <ccfm/linear/linear.hpp>
#include <ccfm/version.hpp>

#include <cstdio>

int main() {
  const ccfm::Scenario s = ccfm::default_scenario();
  const auto r = ccfm::analyze_linear(s.platoon, s.leader.final_speed());
  std::printf("ccfm %s: critical vehicle %zu\n", ccfm::version, r.critical_vehicle);
  return r.critical_vehicle == 3 ? 0 : 1;
}
