// Runs a command line through the shell for black-box tests of the binaries, capturing
// stdout and stderr together. Blocks until the command exits; code is -1 when it did not
// exit normally (killed by a signal).
#ifndef SOFTARM_TESTS_SUPPORT_SHELL_H_
#define SOFTARM_TESTS_SUPPORT_SHELL_H_

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace softarm::testing_support {

struct ShellResult {
  int code;
  std::string out;
};

inline ShellResult RunShell(const std::string& cmd_line) {
  const std::string cmd = cmd_line + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace softarm::testing_support

#endif  // SOFTARM_TESTS_SUPPORT_SHELL_H_
