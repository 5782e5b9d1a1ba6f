// The fault suite's output cases (test_faults.cpp holds the rest): temporaries made before
// the work and removed on SIGINT/SIGTERM however many there are, also under an OpenCL
// runtime's own handlers, and symlinks in sticky world-writable directories.
#include <doctest/doctest.h>

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "io/output_files.h"
#include "io/temporaries.h"
#include "support/cli.h"
#include "support/devices.h"
#include "support/processes.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/image.h"

using namespace volcast;
using test::CliChild;
using test::in_child;
using test::names_in;
using test::start_cli;

TEST_SUITE("faults") {

namespace {
extern "C" void runtime_handler(int) { ::_exit(42); }
}  // namespace

TEST_CASE("SIGTERM with 40 temporaries removes every one (there is no 32-slot limit) and leaves the targets") {
  test::TempDir dir;
  std::vector<io::OutputSpec> specs;
  for (int i = 0; i < 40; ++i) specs.push_back({dir.file("f" + std::to_string(100 + i) + ".exr"), "-o"});
  dir.write("f100.exr", "old");
  const int status = in_child([&] {
    io::OutputFiles files(specs);
    // -> every output's temporary registered from the start
    if (io::registered_temporaries() != 40) return 3;
    for (std::size_t i = 0; i + 1 < specs.size(); ++i)
      files.write(i, [](const std::string& temp) { std::ofstream(temp) << "new"; });
    files.write(39, [](const std::string&) { ::raise(SIGTERM); });
    return 0;
  });
  CHECK(WIFSIGNALED(status));
  if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == SIGTERM);
  if (WIFEXITED(status)) CHECK(WEXITSTATUS(status) == 0);
  CHECK(names_in(dir.path()) == std::vector<std::string>{"f100.exr"});
  CHECK(test::read_file(dir.file("f100.exr")) == "old");
}

TEST_CASE("an OpenCL runtime's SIGINT/SIGTERM handler, before or after the outputs, is chained to after the cleanup") {
  for (int sig : {SIGINT, SIGTERM}) {
    for (bool runtime_first : {true, false}) {
      INFO("signal ", sig, runtime_first ? ", the runtime's handler first" : ", the outputs first");
      test::TempDir dir;
      const std::string a = dir.write("a.exr", "old");
      // A runtime that installs its own handler during its initialisation, as PoCL's LLVM does:
      // -> the temporaries are removed, then the runtime's handler runs (exit 42)
      const int status = in_child([&] {
        auto runtime_init = [&] {
          io::RuntimeSignalScope scope;
          ::signal(sig, runtime_handler);
        };
        if (runtime_first) runtime_init();
        io::OutputFiles files({{a, "-o"}, {dir.file("b.png"), "--png"}});
        if (!runtime_first) runtime_init();
        files.write(0, [](const std::string& temp) { std::ofstream(temp) << "new"; });
        ::raise(sig);
        return 0;
      });
      CHECK(WIFEXITED(status));
      if (WIFEXITED(status)) CHECK(WEXITSTATUS(status) == 42);
      CHECK(names_in(dir.path()) == std::vector<std::string>{"a.exr"});
      CHECK(test::read_file(a) == "old");
    }
  }
  // A handler the host had before (Python's) is the host's: volcast's is not installed over it
  const int status = in_child([] {
    ::signal(SIGINT, runtime_handler);
    test::TempDir dir;
    io::OutputFiles files({{dir.file("x.exr"), "-o"}});
    struct sigaction now {};
    ::sigaction(SIGINT, nullptr, &now);
    return now.sa_handler == runtime_handler ? 0 : 5;
  });
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}

TEST_CASE("volcast render --backend opencl ended by SIGTERM or SIGINT mid-render leaves no temporary and the old outputs") {
  if (test::devices_under_test().empty()) return;
  // A batch of 20 frames with PNGs (40 outputs), ended by SIGTERM once frame 0 is done: frame
  // 0's files are being written while frame 1 renders, after PoCL installed its handlers
  {
    test::TempDir dir;
    dir.write("b_0000.exr", "old");
    CliChild c = start_cli({"render", "--backend", "opencl", "--size", "256x256", "--frames", "orbit:20", "-o",
                            dir.file("b.exr"), "--png", dir.file("b.png")});
    const bool rendered = c.wait_for("frame 0 of 20");
    const int status = c.stop(SIGTERM);
    INFO(c.output);
    CHECK(rendered);
    CHECK(WIFSIGNALED(status));
    if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == SIGTERM);
    CHECK(names_in(dir.path()) == std::vector<std::string>{"b_0000.exr"});
    CHECK(test::read_file(dir.file("b_0000.exr")) == "old");
  }
  // One 2048^2 frame, ended by SIGINT once the runtime's handlers are in place (its temporary
  // exists from before rendering)
  test::TempDir dir;
  const std::string out = dir.write("one.exr", "old");
  CliChild c = start_cli({"render", "--backend", "opencl", "--size", "2048x2048", "-o", out});
  bool ready = false;
  for (int i = 0; i < 12000 && !ready; ++i) {
    ready = test::llvm_handlers_in(c.pid) && names_in(dir.path()).size() == 2;
    if (!ready) ::usleep(10000);
  }
  ::usleep(200000);
  const int status = c.stop(SIGINT);
  INFO(c.output);
  if (!ready) MESSAGE("the OpenCL runtime installed no SIGHUP handler (not PoCL?): SIGINT was sent after 120 s");
  CHECK(WIFSIGNALED(status));
  if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == SIGINT);
  CHECK(names_in(dir.path()) == std::vector<std::string>{"one.exr"});
  CHECK(test::read_file(out) == "old");
}

TEST_CASE("an output's temporary is made before rendering: a device output with an unusable TMPDIR fails at once") {
  test::TempDir dir;
  const std::string missing = dir.file("missing");
  // -> refused with exit 1 naming the directory, before the frame is rendered (no summary line)
  const test::Run r = test::run_cli("render --backend scalar --size 64x64 -o /dev/null", "TMPDIR='" + missing + "'");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("cannot write '/dev/null': cannot create a temporary file in '" + missing +
                      "': No such file or directory") != std::string::npos);
  CHECK(r.output.find("64x64, scalar") == std::string::npos);
  // The same through the library, and a regular output's directory is checked as before
  setenv("TMPDIR", missing.c_str(), 1);
  CHECK_THROWS_WITH_AS(write_exr(Image(2, 2), "/dev/null"), doctest::Contains("cannot create a temporary file"), InputError);
  unsetenv("TMPDIR");
  CHECK(names_in(dir.path()).empty());
}

TEST_CASE("a symlink output in a sticky world-writable directory is followed only if the caller's or the directory owner's") {
  test::TempDir dir;
  REQUIRE(::chmod(dir.path().c_str(), 0755) == 0);
  const std::string sticky = dir.file("sticky"), elsewhere = dir.file("elsewhere");
  REQUIRE(::mkdir(sticky.c_str(), 0777) == 0);
  REQUIRE(::chmod(sticky.c_str(), 01777) == 0);
  REQUIRE(::mkdir(elsewhere.c_str(), 0777) == 0);
  REQUIRE(::chmod(elsewhere.c_str(), 0777) == 0);
  const std::string victim = dir.write("elsewhere/victim.exr", "victim");
  const std::string link = sticky + "/out.exr";
  REQUIRE(::symlink(victim.c_str(), link.c_str()) == 0);
  // -> the caller's own link is followed: the target replaced, the link kept
  write_exr(Image(2, 2), link);
  CHECK(read_exr(victim).width() == 2);
  struct stat st {};
  CHECK((::lstat(link.c_str(), &st) == 0 && S_ISLNK(st.st_mode)));
  if (::geteuid() != 0) {
    MESSAGE("not root: links owned by another user cannot be made here; the refusals run as root (CI)");
    return;
  }
  // -> root, a link owned by uid 12345 in root's sticky directory: refused, the target untouched
  dir.write("elsewhere/victim.exr", "victim");
  REQUIRE(::lchown(link.c_str(), 12345, 12345) == 0);
  const std::string refused = "-o: refusing to follow the symlink '" + link + "': it is owned by uid 12345 in the " +
                              "sticky world-writable directory '" + sticky + "' (owned by uid 0)";
  CHECK_THROWS_WITH_AS(io::OutputFiles({{link, "-o"}}), doctest::Contains(refused.c_str()), InputError);
  CHECK_THROWS_WITH_AS(write_exr(Image(2, 2), link), doctest::Contains("fs.protected_symlinks"), InputError);
  CHECK(test::read_file(victim) == "victim");
  CHECK(names_in(sticky) == std::vector<std::string>{"out.exr"});
  // -> followed where the directory is not sticky, or is the link owner's
  REQUIRE(::chmod(sticky.c_str(), 0777) == 0);
  CHECK_NOTHROW(io::OutputFiles({{link, "-o"}}));
  REQUIRE(::chmod(sticky.c_str(), 01777) == 0);
  REQUIRE(::chown(sticky.c_str(), 12345, 12345) == 0);
  CHECK_NOTHROW(io::OutputFiles({{link, "-o"}}));
  REQUIRE(::chown(sticky.c_str(), 0, 0) == 0);
  // -> a caller who is not root (uid 65534) follows its own link and root's (the directory's
  // owner's), not uid 12345's
  const std::string own = sticky + "/own.exr", roots = sticky + "/roots.exr";
  REQUIRE(::symlink((elsewhere + "/v1.exr").c_str(), own.c_str()) == 0);
  REQUIRE(::symlink((elsewhere + "/v2.exr").c_str(), roots.c_str()) == 0);
  REQUIRE(::lchown(own.c_str(), 65534, 65534) == 0);
  const int status = in_child([&] {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) return 10;
    try {
      io::OutputFiles files({{link, "-o"}});
      return 11;
    } catch (const InputError& e) {
      if (std::string(e.what()).find("owned by uid 12345") == std::string::npos) return 12;
    }
    io::OutputFiles files({{own, "-o"}, {roots, "--png"}});
    return 0;
  });
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}

}  // TEST_SUITE
