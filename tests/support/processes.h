// Child processes for the fault tests: a function run in a fork, the CLI started with its
// output in a pipe (to signal it mid-run), and a directory's names.
#pragma once

#include <doctest/doctest.h>

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "support/cli.h"
#include "support/temp_dir.h"

namespace volcast::test {

// The names in a directory, sorted (a temporary left behind shows here)
inline std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Runs `body` in a child process (SIGINT and SIGTERM at their default actions) and returns
// its wait status; `body` returns the child's exit code
template <class F>
int in_child(F body) {
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    int code = 99;
    try {
      code = body();
    } catch (...) {
      code = 98;
    }
    ::_exit(code);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  return status;
}

// The volcast CLI started with `args`, its stdout and stderr into a pipe
struct CliChild {
  pid_t pid = -1;
  int out = -1;
  std::string output;
  // Reads the output until it holds `text` (true) or the process closes it or 120 s pass
  bool wait_for(const std::string& text) {
    for (int waited = 0; output.find(text) == std::string::npos; ) {
      struct pollfd p {out, POLLIN, 0};
      if (::poll(&p, 1, 100) == 0) {
        if ((waited += 100) > 120000) return false;
        continue;
      }
      char buf[4096];
      const ssize_t n = ::read(out, buf, sizeof buf);
      if (n <= 0) return false;
      output.append(buf, std::size_t(n));
    }
    return true;
  }
  // Signals it and returns its wait status
  int stop(int sig) {
    ::kill(pid, sig);
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    ::close(out);
    return status;
  }
};

inline CliChild start_cli(std::vector<std::string> args) {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  CliChild c;
  c.pid = ::fork();
  REQUIRE(c.pid >= 0);
  if (c.pid == 0) {
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::close(fds[1]);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    // (the CLI of VOLCAST_CLI where set: .ci/nonroot-faults runs a copy another user can reach)
    std::string cli = cli_path();
    ::setenv("LSAN_OPTIONS", cli_lsan_options().c_str(), 1);
    args.insert(args.begin(), cli);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(cli.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  c.out = fds[0];
  return c;
}

// Whether /proc/PID/status lists SIGHUP among the caught signals: PoCL's LLVM catches it
// (volcast does not), so its handlers are in place
inline bool llvm_handlers_in(pid_t pid) {
  const std::string status = test::read_file("/proc/" + std::to_string(pid) + "/status");
  const std::size_t at = status.find("SigCgt:\t");
  return at != std::string::npos && (std::stoull(status.substr(at + 8, 16), nullptr, 16) & 1u) != 0;
}

}  // namespace volcast::test
