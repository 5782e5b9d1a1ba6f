// Runs the volcast CLI (the binary the build made, VOLCAST_CLI) through the shell.
#pragma once

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace volcast::test {

struct Run {
  int exit_code;       // -1 when a signal ended it
  std::string output;  // stdout and stderr together
};

// The CLI under test: VOLCAST_CLI from the environment (a copy of the build's, as .ci/run
// hands the fault suite to a user without root), else the binary the build made
inline std::string cli_path() {
  const char* from_env = std::getenv("VOLCAST_CLI");
  return from_env && *from_env ? from_env : VOLCAST_CLI;
}

// The source tree's test data: VOLCAST_SOURCE_DIR from the environment, else the build's
inline std::string source_dir() {
  const char* from_env = std::getenv("VOLCAST_SOURCE_DIR");
  return from_env && *from_env ? from_env : VOLCAST_SOURCE_DIR;
}

// LeakSanitizer's options for the CLI subprocesses (they matter only in the sanitizer build):
// no TLS scanning, whose walk of a bogus dynamic-TLS entry crashed LSan's tracer at the CLI's
// exit in some memory layouts (glibc 2.36, clang 14), with tests/lsan_cli.supp for what only
// TLS holds; LSAN_OPTIONS from the environment where set
inline std::string cli_lsan_options() {
  const char* from_env = std::getenv("LSAN_OPTIONS");
  if (from_env && *from_env) return from_env;
  return "use_tls=0:print_suppressions=0:suppressions=" + source_dir() + "/tests/lsan_cli.supp";
}

// Runs the CLI with `env` (assignments such as "OCL_ICD_VENDORS=/none", or a shell prefix
// such as "ulimit -v 400000;") before it.
inline Run run_cli(const std::string& args, const std::string& env = "") {
  const std::string cmd =
      "export LSAN_OPTIONS='" + cli_lsan_options() + "'; " + env + " '" + cli_path() + "' " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  REQUIRE(pipe);
  std::string out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace volcast::test
