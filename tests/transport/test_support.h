// Helpers shared by the transport tests: per-test loopback settings.
//
// Contract: LoopbackSettings() gives settings confined to 127.0.0.1 with a domain id
// and run id derived from the running test's name and the process id, so tests that
// ctest runs in parallel never exchange data. Nothing blocks; nothing fails.
#ifndef SOFTARM_TESTS_TRANSPORT_TEST_SUPPORT_H_
#define SOFTARM_TESTS_TRANSPORT_TEST_SUPPORT_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <functional>
#include <ostream>
#include <string>

#include "libs/transport/transport.h"

namespace softarm::transport {

// Readable test parameters in gtest/ctest output ("fastdds" instead of a byte dump).
inline void PrintTo(Backend backend, std::ostream* os) { *os << BackendName(backend); }

}  // namespace softarm::transport

namespace softarm::transport::testing {

inline std::string CurrentTestName() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info == nullptr) return "none";
  return std::string(info->test_suite_name()) + "." + info->name();
}

inline TransportSettings LoopbackSettings(Backend backend, const std::string& suffix = "") {
  const std::string name = CurrentTestName();
  TransportSettings s;
  s.backend = backend;
  s.loopback_only = true;
  // Domains 120..219, spread by test name; the run id makes topics unique anyway.
  s.domain_id = 120 + static_cast<std::uint32_t>(std::hash<std::string>{}(name) % 100);
  // Built piecewise: GCC 12 warns (-Wrestrict, falsely) on "t" + std::to_string(...).
  std::string run = "t";
  run += std::to_string(::getpid());
  run += '_';
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    run += ok ? c : '_';
  }
  s.run_id = run.substr(0, 56) + suffix.substr(0, 8);
  return s;
}

}  // namespace softarm::transport::testing

#endif  // SOFTARM_TESTS_TRANSPORT_TEST_SUPPORT_H_
