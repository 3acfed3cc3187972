// libFuzzer target of the policy-file reader (libs/policy/policy_file.h): unframe, parse,
// CheckPolicyFile(). Inputs whose first byte is odd are taken as a PolicyFile message and
// framed with a correct CRC first, so the fuzzer reaches the checks behind the frame.
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>

#include "libs/nn/mlp.h"
#include "libs/nn/network_codec.h"
#include "libs/policy/policy_file.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace softarm;

std::string GoodMessage() {
  std::mt19937_64 rng(1);
  nn::Mlp actor({.input_size = env::kObsDim, .hidden = {8}, .output_size = env::kActionDim});
  actor.Initialize(rng, 3e-3f);
  return policy::MakePolicyFile(nn::MlpToProto(actor), policy::ToProto(env::EnvSettings{}),
                                {.policy_version = 3, .updates = 100, .run_id = "r"})
      .SerializeAsString();
}

bool Load(std::string_view bytes) {
  const util::Result<std::string_view> message = policy::UnframePolicyFile(bytes);
  if (!message.ok()) return false;
  proto::PolicyFile file;
  if (!file.ParseFromArray(message->data(), static_cast<int>(message->size()))) return false;
  return policy::CheckPolicyFile(file).ok();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  const std::string message = GoodMessage();
  fuzz::WriteSeeds(fuzz::SeedDir(*argc, *argv),
                   {policy::FramePolicyFile(message), std::string(1, '\x01') + message});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (size > 0 && (data[0] & 1)) {
    Load(policy::FramePolicyFile(bytes.substr(1)));
  } else {
    Load(bytes);
  }
  return 0;
}
