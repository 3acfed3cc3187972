// libFuzzer target of the trajectory CSV reader of `softarm play --trajectory-file`
// (services/cli/trajectory_file.h).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "services/cli/trajectory_file.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  softarm::fuzz::WriteSeeds(
      softarm::fuzz::SeedDir(*argc, *argv),
      {"step,x,y,z\n0,160,70,300\n50,150,60,310\n", "# a line\nstep,x,y,z\n\n0, 1e2 ,2,3\n"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  (void)softarm::cli::ParseTrajectoryCsv(text, "fuzz", 10);  // must not throw or crash
  return 0;
}
