// `--set` strings on the paper's platoon: the input is split at newlines into
// KEY=VALUE overrides (a newline inside one value is tested too, as the last
// line's remainder), and the first line as a --vary axis. Anything but a
// scenario or an InputError is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/studies/parameter_sweep.hpp"

// The first line as a `--vary` axis too (plain and geometric), with the keys'
// check a sweep makes before it runs.
void vary_axis(const std::string& line) {
  for (const bool log : {false, true}) try {
      const ccfm::SweepAxis axis = ccfm::parse_sweep_axis(line, log);
      const std::vector<ccfm::SweepAxis> axes{axis};
      if (ccfm::sweep_size(axes) <= 64) {
        static const ccfm::StudyCase base = ccfm::study_case(ccfm::default_scenario());
        ccfm::check_sweep_keys(base, axes);
        (void)ccfm::sweep_point_values(axes, 0);
      }
    } catch (const ccfm::InputError&) {
    }
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  vary_axis(text.substr(0, text.find('\n')));
  (void)ccfm::valid_utf8(text);
  try {
    std::vector<ccfm::Override> overrides;
    std::size_t from = 0;
    for (int k = 0; k < 4 && from <= text.size(); ++k) {
      const std::size_t nl = k == 3 ? std::string::npos : text.find('\n', from);
      const std::string part = text.substr(from, nl == std::string::npos ? std::string::npos : nl - from);
      overrides.push_back(ccfm::Override::parse(part));
      if (nl == std::string::npos) break;
      from = nl + 1;
    }
    const ccfm::Scenario s = ccfm::default_scenario(overrides);
    (void)s.platoon.beta_star(1, s.leader.final_speed());
  } catch (const ccfm::InputError&) {
  }
  return 0;
}
