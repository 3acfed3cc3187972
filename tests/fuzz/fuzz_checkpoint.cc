// libFuzzer target of the checkpoint reader: rl::Learner::LoadCheckpoint() on a small
// learner. Inputs whose first byte is odd are split into a Checkpoint message and a raw
// section (second byte: the split point in 1/256ths) and framed with a correct CRC
// (rl::FrameCheckpoint), so the fuzzer reaches the sanity checks behind the frame: sizes
// that do not fit must be refused, never crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "libs/rl/checkpoint.h"
#include "libs/rl/learner.h"
#include "libs/util/atomic_file.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace softarm;

rl::LearnerSettings Settings() {
  rl::LearnerSettings s = *rl::Preset("default");
  s.obs_dim = 9;
  s.action_dim = 6;
  s.actor_hidden = {8};
  s.critic_hidden = {8};
  s.batch_size = 4;
  s.replay.capacity = 64;
  return s;
}

rl::Learner& TheLearner() {
  static rl::Learner* learner = new rl::Learner(Settings());
  return *learner;
}

std::string Path() {
  return (std::filesystem::temp_directory_path() /
          ("softarm_fuzz_ckpt_" + std::to_string(::getpid()) + ".ckpt"))
      .string();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  fuzz::QuietProtobuf();
  const std::string dir = fuzz::SeedDir(*argc, *argv);
  if (dir.empty()) return 0;
  // A real checkpoint of a learner that saw a few transitions.
  rl::Learner learner(Settings());
  for (int i = 0; i < 16; ++i) {
    const std::vector<float> obs(9, 0.1f * i), next_obs(9, 0.2f), action(6, 0.0f);
    learner.replay().Add({.obs = obs, .action = action, .reward = -1.0f, .next_obs = next_obs});
  }
  const std::string path = Path();
  if (!learner.SaveCheckpoint(path).ok()) return 0;
  auto bytes = util::ReadFile(path);
  std::filesystem::remove(path);
  if (!bytes.ok()) return 0;
  std::vector<std::string> seeds = {*bytes};
  if (const auto unframed = rl::UnframeCheckpoint(*bytes); unframed.ok()) {
    const std::string_view message = unframed->message, raw = unframed->trailer;
    const auto split = static_cast<unsigned char>(255 * message.size() / bytes->size());
    seeds.push_back(std::string("\x01") + static_cast<char>(split) + std::string(message) +
                    std::string(raw));
  }
  fuzz::WriteSeeds(dir, seeds);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string contents(reinterpret_cast<const char*>(data), size);
  if (size >= 2 && (data[0] & 1)) {
    const std::string body = contents.substr(2);
    const std::size_t split = body.size() * data[1] / 256;
    const std::string raw = body.substr(split);
    contents = rl::FrameCheckpoint(std::string_view(body).substr(0, split), raw.size(),
                                   [&raw](std::string* out) { out->append(raw); });
  }
  static const std::string path = Path();
  { std::ofstream(path, std::ios::binary | std::ios::trunc) << contents; }
  (void)TheLearner().LoadCheckpoint(path);
  return 0;
}
