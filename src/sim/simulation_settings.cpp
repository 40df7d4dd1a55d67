#include "ccfm/sim/simulation_settings.hpp"

namespace ccfm {

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names{"rk4", "adaptive", "euler"};  // Method's order
  return names;
}

const std::vector<std::string>& start_names() {
  static const std::vector<std::string> names{"equilibrium", "cruise", "rest"};  // Start's order
  return names;
}

const std::vector<std::string>& trajectory_format_names() {
  static const std::vector<std::string> names{"csv", "netcdf"};  // TrajectoryFormat's order
  return names;
}

std::string to_string(Method m) { return method_names().at(static_cast<std::size_t>(m)); }
std::string to_string(Start s) { return start_names().at(static_cast<std::size_t>(s)); }
std::string to_string(TrajectoryFormat f) { return trajectory_format_names().at(static_cast<std::size_t>(f)); }

}  // namespace ccfm
