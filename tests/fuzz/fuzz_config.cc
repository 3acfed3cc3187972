// libFuzzer target of the configuration reader: a config file's text through
// config::ParseConfigText() and services::LoadRunConfigFrom() (every key's parser and
// check, the cross checks). Anything may be refused with ConfigError; nothing may crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "libs/config/loader.h"
#include "services/common/run_config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  using namespace softarm;
  fuzz::WriteSeeds(fuzz::SeedDir(*argc, *argv),
                   {services::DumpRunConfig(services::PresetConfig("default")),
                    "preset = paper\nlearner.batch_size = 64\ntrain.workers = 3\n",
                    "learner.actor_hidden = 32,32\ntransport.peers = 10.0.0.1,10.0.0.2\n"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace softarm;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto values = config::ParseConfigText(text, "fuzz.conf");
    services::LoadRunConfigFrom(values, {});
  } catch (const config::ConfigError&) {
  }
  return 0;
}
