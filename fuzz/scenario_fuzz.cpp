// Any input either parses into a valid Scenario or raises InputError; anything
// else (a crash, a sanitizer report, another exception) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Inputs of the form "<toml>\n#--set K=V" also exercise the override path.
  std::vector<ccfm::Override> overrides;
  const auto cut = text.rfind("\n#--set ");
  try {
    if (cut != std::string::npos) overrides.push_back(ccfm::Override::parse(text.substr(cut + 8)));
    const ccfm::Scenario s = ccfm::parse_scenario(text.substr(0, cut), "fuzz.toml", overrides, "/nonexistent");
    (void)s.platoon.beta_star(1, s.leader.final_speed());
  } catch (const ccfm::InputError&) {
  }
  return 0;
}
