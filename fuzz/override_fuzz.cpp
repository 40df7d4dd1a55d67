// `--set` strings on the paper's platoon: the input is split at newlines into
// KEY=VALUE overrides (a newline inside one value is tested too, as the last
// line's remainder). Anything but a scenario or an InputError is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ccfm/error.hpp"
#include "ccfm/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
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
