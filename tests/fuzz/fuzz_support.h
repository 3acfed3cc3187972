// Shared by the libFuzzer targets of tests/fuzz: seed files for a first corpus.
//
// Each target accepts `--seeds=DIR` on its command line (libFuzzer ignores flags that
// start with "--"): LLVMFuzzerInitialize() then writes the target's seed inputs into DIR
// before fuzzing starts, so tests/fuzz/fuzz.sh needs no corpus in the repository.
#ifndef SOFTARM_TESTS_FUZZ_FUZZ_SUPPORT_H_
#define SOFTARM_TESTS_FUZZ_FUZZ_SUPPORT_H_

#include <google/protobuf/stubs/logging.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace softarm::fuzz {

// Protobuf logs every refused string field (invalid UTF-8): noise, not findings.
inline void QuietProtobuf() {
  google::protobuf::SetLogHandler(
      [](google::protobuf::LogLevel, const char*, int, const std::string&) {});
}

inline std::string SeedDir(int argc, char** argv) {
  constexpr std::string_view kFlag = "--seeds=";
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a.substr(0, kFlag.size()) == kFlag) return std::string(a.substr(kFlag.size()));
  }
  return "";
}

inline void WriteSeeds(const std::string& dir, const std::vector<std::string>& seeds) {
  QuietProtobuf();
  if (dir.empty()) return;
  std::filesystem::create_directories(dir);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    std::ofstream(std::filesystem::path(dir) / ("seed_" + std::to_string(i)), std::ios::binary)
        << seeds[i];
  }
}

}  // namespace softarm::fuzz

#endif  // SOFTARM_TESTS_FUZZ_FUZZ_SUPPORT_H_
