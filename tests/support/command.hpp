// Running a user's command line from a system test: its output and exit code.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace teleop::testing {

struct CommandResult {
  int exit_code;       ///< -1 when it could not start or did not exit normally
  std::string output;  ///< stdout (add 2>&1 to the command line for stderr)
};

/// Runs `command_line` through the shell (popen) and waits for it.
inline CommandResult run_command(const std::string& command_line) {
  CommandResult r{-1, ""};
  FILE* p = popen(command_line.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.output.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace teleop::testing
