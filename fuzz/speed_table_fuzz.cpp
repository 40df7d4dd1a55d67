// The leader's speed-table reader on arbitrary bytes: each input is written to
// a file and read back as a table, then as a leader profile. Anything but a
// table or an InputError (a crash, a sanitizer report, another exception) is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "ccfm/core/error.hpp"
#include "ccfm/io/scenario.hpp"
#include "ccfm/model/leader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/ccfm_table_fuzz." + std::to_string(::getpid()) + ".csv";
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    const ccfm::LeaderProfile p(ccfm::read_speed_table(path));
    (void)p.position(1.0);
    (void)p.final_speed();
  } catch (const ccfm::InputError&) {
  }
  return 0;
}
