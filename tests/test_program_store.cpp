// Program binaries kept on disk between processes (engine/src/opencl/program_store.h): the
// keys, the files and what is passed over, the directory the environment gives, and a
// program loaded from the store against the one built from source, in-process and as two CLI
// processes.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/stat.h>

#include <ctime>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "opencl/program_store.h"
#include "support/cli.h"
#include "support/devices.h"
#include "support/temp_dir.h"
#include "volcast/image.h"

#ifdef VOLCAST_WITH_OPENCL
#include "opencl/cl.h"
#include "opencl/device.h"
#include "opencl/program_cache.h"
#endif

using namespace volcast;
using test::TempDir;

namespace {

// Sets an environment variable for a scope, restoring what was there
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

std::vector<unsigned char> bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<unsigned char> b(n);
  for (auto& c : b) c = static_cast<unsigned char>(rng());
  return b;
}

ino_t inode_of(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? st.st_ino : 0;
}

}  // namespace

TEST_SUITE("program store") {

TEST_CASE("program keys change with the device, the options and the source, and name files of 32 hex digits") {
  const ocl::ProgramKey k = ocl::program_key("PoCL\ncpu", "-DVC_A=1", "kernel void k() {}");
  CHECK(k.name.size() == 32);
  CHECK(k.name.find_first_not_of("0123456789abcdef") == std::string::npos);
  CHECK(k.hash.size() == 16);
  CHECK(ocl::program_key("PoCL\ncpu", "-DVC_A=1", "kernel void k() {}").name == k.name);
  CHECK(ocl::program_key("PoCL\ngpu", "-DVC_A=1", "kernel void k() {}").name != k.name);
  CHECK(ocl::program_key("PoCL\ncpu", "-DVC_A=2", "kernel void k() {}").name != k.name);
  CHECK(ocl::program_key("PoCL\ncpu", "-DVC_A=1", "kernel void k() { }").name != k.name);
  // The parts are delimited: moving text from one part to the next is another key
  CHECK(ocl::program_key("PoCL\ncpu-DVC_A=1", "", "kernel void k() {}").name != k.name);
}

TEST_CASE("the store gives back what it kept and passes over files that are short, damaged or another key's") {
  TempDir dir;
  const std::string store = dir.file("a/b/programs");  // (made as needed)
  const ocl::ProgramKey one = ocl::program_key("dev", "-DONE", "src"), two = ocl::program_key("dev", "-DTWO", "src");
  CHECK_FALSE(ocl::load_program_binary(store, one));  // nothing kept yet
  const std::vector<unsigned char> b1 = bytes(5000, 1), b2 = bytes(3000, 2);
  REQUIRE(ocl::store_program_binary(store, one, b1));
  REQUIRE(ocl::store_program_binary(store, two, b2));
  CHECK(ocl::load_program_binary(store, one) == b1);
  CHECK(ocl::load_program_binary(store, two) == b2);
  const std::string f1 = store + "/" + one.name, f2 = store + "/" + two.name;
  const std::string whole = test::read_file(f1);
  SUBCASE("truncated") { std::ofstream(f1, std::ios::binary | std::ios::trunc) << whole.substr(0, whole.size() - 1); }
  SUBCASE("a byte more") { std::ofstream(f1, std::ios::binary | std::ios::app) << 'x'; }
  SUBCASE("only the head") { std::ofstream(f1, std::ios::binary | std::ios::trunc) << whole.substr(0, 20); }
  SUBCASE("another magic") {
    std::string damaged = whole;
    damaged[0] = 'W';
    std::ofstream(f1, std::ios::binary | std::ios::trunc) << damaged;
  }
  SUBCASE("another key's file under this name") {
    std::ofstream(f1, std::ios::binary | std::ios::trunc) << test::read_file(f2);
  }
  SUBCASE("empty") { std::ofstream(f1, std::ios::binary | std::ios::trunc); }
  CHECK_FALSE(ocl::load_program_binary(store, one));
  CHECK(ocl::load_program_binary(store, two) == b2);
  // The next build's binary replaces it
  REQUIRE(ocl::store_program_binary(store, one, b1));
  CHECK(ocl::load_program_binary(store, one) == b1);
}

TEST_CASE("the store holds at most kStoreFiles programs: one more removes the least recently used, and a load renews one") {
  TempDir dir;
  const std::string store = dir.file("programs");
  std::vector<ocl::ProgramKey> keys;
  for (std::size_t i = 0; i < ocl::kStoreFiles; ++i) {
    keys.push_back(ocl::program_key("dev", "-DN=" + std::to_string(i), "src"));
    REQUIRE(ocl::store_program_binary(store, keys.back(), bytes(16, unsigned(i))));
  }
  // Ages apart: key i modified i seconds after the epoch of the test, key 0 the oldest
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const timespec t[2] = {{1000000 + time_t(i), 0}, {1000000 + time_t(i), 0}};
    REQUIRE(::utimensat(AT_FDCWD, (store + "/" + keys[i].name).c_str(), t, 0) == 0);
  }
  CHECK(ocl::load_program_binary(store, keys[0]));  // renewed: now the most recent
  const ocl::ProgramKey extra = ocl::program_key("dev", "-DEXTRA", "src");
  REQUIRE(ocl::store_program_binary(store, extra, bytes(16, 999)));
  CHECK(ocl::load_program_binary(store, extra));
  CHECK(ocl::load_program_binary(store, keys[0]));
  CHECK_FALSE(ocl::load_program_binary(store, keys[1]));  // the least recently used
  for (std::size_t i = 2; i < keys.size(); ++i) CHECK(ocl::load_program_binary(store, keys[i]));
}

TEST_CASE("a store that cannot be made keeps nothing, leaves nothing behind and raises nothing") {
  TempDir dir;
  const std::string file = dir.write("plain", "not a directory");
  const ocl::ProgramKey k = ocl::program_key("dev", "", "src");
  CHECK_FALSE(ocl::store_program_binary(file + "/programs", k, bytes(100, 3)));
  CHECK(test::read_file(file) == "not a directory");
  CHECK_FALSE(ocl::load_program_binary(file + "/programs", k));
  CHECK_FALSE(ocl::store_program_binary("", k, bytes(100, 3)));   // (no store)
  CHECK_FALSE(ocl::store_program_binary(dir.path(), k, {}));       // (no binary)
  CHECK_FALSE(test::file_exists(dir.file(k.name)));
}

TEST_CASE("VOLCAST_CACHE_DIR gives the store's directory and off turns it off; else XDG_CACHE_HOME, else HOME") {
  {
    const ScopedEnv cache("VOLCAST_CACHE_DIR", "/somewhere/volcast");
    CHECK(ocl::program_store_dir() == "/somewhere/volcast/programs");
  }
  {
    const ScopedEnv cache("VOLCAST_CACHE_DIR", "off");
    CHECK(ocl::program_store_dir().empty());
  }
  const ScopedEnv cache("VOLCAST_CACHE_DIR", nullptr);
  {
    const ScopedEnv xdg("XDG_CACHE_HOME", "/xdg");
    CHECK(ocl::program_store_dir() == "/xdg/volcast/programs");
  }
  const ScopedEnv xdg("XDG_CACHE_HOME", nullptr);
  {
    const ScopedEnv home("HOME", "/home/someone");
    CHECK(ocl::program_store_dir() == "/home/someone/.cache/volcast/programs");
  }
  const ScopedEnv home("HOME", nullptr);
  CHECK(ocl::program_store_dir().empty());
}

#ifdef VOLCAST_WITH_OPENCL
TEST_CASE("a program loaded from the store computes what the one built from source computes, and a damaged binary is built again") {
  for (const DeviceInfo& d : test::devices_under_test()) {
    INFO("device ", d.label());
    TempDir dir;
    const ScopedEnv cache("VOLCAST_CACHE_DIR", dir.path().c_str());
    const auto device = ocl::device_context(d.index);
    const std::string source =
        "__kernel void k(__global float* x) { const int i = get_global_id(0); x[i] = sqrt((float)i) * SCALE; }";
    const std::string options = "-cl-std=CL1.2 -DSCALE=1.5f";
    auto run = [&](const ocl::BuiltProgram& built) {
      std::vector<float> out(64, -1.0f);
      cl::Buffer buffer(device->context, CL_MEM_READ_WRITE, out.size() * sizeof(float));
      cl::Kernel kernel(built.program, "k");
      kernel.setArg(0, buffer);
      device->queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(out.size()));
      device->queue.enqueueReadBuffer(buffer, CL_TRUE, 0, out.size() * sizeof(float), out.data());
      return out;
    };
    const ocl::BuiltProgram first = ocl::build_program(*device, "store_test.cl", source, options);
    CHECK_FALSE(first.from_disk);
    const std::string programs = dir.file("programs");
    const ocl::ProgramKey key = ocl::program_key(d.platform + "\n" + d.name + "\n" + d.driver_version + "\n" + d.opencl_c_version,
                                                 options, "/* volcast build options: " + options + " */\n" + source);
    REQUIRE(test::file_exists(programs + "/" + key.name));
    const ocl::BuiltProgram second = ocl::build_program(*device, "store_test.cl", source, options);
    CHECK(second.from_disk);
    const std::vector<float> a = run(first), b = run(second);
    CHECK(a == b);
    CHECK(a[49] == doctest::Approx(7 * 1.5));
    // Another option is another program, built from source
    CHECK_FALSE(ocl::build_program(*device, "store_test.cl", source, "-cl-std=CL1.2 -DSCALE=2.5f").from_disk);
    // A binary the runtime refuses (the file's check passes: the bytes are junk) is built again and replaced
    REQUIRE(ocl::store_program_binary(programs, key, bytes(4096, 9)));
    const ocl::BuiltProgram rebuilt = ocl::build_program(*device, "store_test.cl", source, options);
    CHECK_FALSE(rebuilt.from_disk);
    CHECK(run(rebuilt) == a);
    CHECK(ocl::build_program(*device, "store_test.cl", source, options).from_disk);
  }
}

TEST_CASE("two CLI processes: the second loads the first's program binary and writes the same image bits") {
  if (test::devices_under_test().empty()) return;
  TempDir dir;
  const std::string env = "VOLCAST_CACHE_DIR='" + dir.path() + "'";
  const std::string args = " render --backend opencl --size 48x40 --no-estimate --quiet -o ";
  const test::Run a = test::run_cli(args + "'" + dir.file("a.exr") + "'", env);
  REQUIRE_MESSAGE(a.exit_code == 0, a.output);
  // The one file the render kept (its inode stays: the second process loads it, writes none)
  std::string name;
  {
    FILE* pipe = popen(("ls '" + dir.file("programs") + "'").c_str(), "r");
    REQUIRE(pipe);
    char line[256] = {};
    while (std::fgets(line, sizeof line, pipe)) name = std::string(line).substr(0, 32);
    pclose(pipe);
  }
  REQUIRE(name.size() == 32);
  const ino_t before = inode_of(dir.file("programs/" + name));
  const test::Run b = test::run_cli(args + "'" + dir.file("b.exr") + "'", env);
  REQUIRE_MESSAGE(b.exit_code == 0, b.output);
  CHECK(inode_of(dir.file("programs/" + name)) == before);
  const Image ia = read_exr(dir.file("a.exr")), ib = read_exr(dir.file("b.exr"));
  CHECK(ia.rgba() == ib.rgba());
  CHECK(ia.depth() == ib.depth());
}
#endif

}  // TEST_SUITE
