// Test helper for util::Result / util::Status (libs/util/result.h): Keep() copies a
// failed result's message into a string the assertions read, so a test can check a
// refusal's wording next to its outcome. Header-only, no I/O.
#ifndef SOFTARM_TESTS_SUPPORT_RESULT_TESTING_H_
#define SOFTARM_TESTS_SUPPORT_RESULT_TESTING_H_

#include <string>
#include <utility>

namespace softarm::testing_support {

// Stores a failed result's message in *error and passes the result on.
template <class R>
R Keep(R result, std::string* error) {
  if (!result.ok()) *error = result.error().message();
  return result;
}

}  // namespace softarm::testing_support

#endif  // SOFTARM_TESTS_SUPPORT_RESULT_TESTING_H_
