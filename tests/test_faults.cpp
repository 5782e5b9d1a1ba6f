// The fault suite of issue 19: outputs that are not regular files, symlinks, modes, outputs
// that are inputs or each other, transactions and signals; hostile reads (FIFOs, a gzip
// bomb, EXR headers, oversized scenes, memory limits); inputs that used to render NaN; and
// results that used to be silently wrong (single slices, lost DICOM slices, duplicate keys).
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "io/output_files.h"
#include "invariant.h"
#include "io/volume_io.h"
#include "memory_budget.h"
#include "render_common.h"
#include "support/scenes.h"
#include "support/backends.h"
#include "support/devices.h"
#include "support/cli.h"
#include "support/readers.h"
#include "support/temp_dir.h"
#include "volcast/error.h"
#include "volcast/image.h"
#include "volcast/renderer.h"
#include "volcast/scene.h"

using namespace volcast;
using test::run_cli;

TEST_SUITE("faults") {

namespace {

// (unlit: a scene without lights gets a headlight, and with it shading gradients)
const char* kScene = R"({"volume": {"generator": "sphere", "dims": [16, 16, 16], "dtype": "uint8", "value": 200},
  "transfer": {"points": [[0, 0, 0, 0, 0], [200, 1, 0.5, 0.2, 0.3]]}, "lights": [],
  "camera": {"width": 20, "height": 10}})";

mode_t type_of(const std::string& path) {
  struct stat st {};
  REQUIRE(::lstat(path.c_str(), &st) == 0);
  return st.st_mode & S_IFMT;
}

// The names in a directory, sorted (temporaries left behind would show here)
std::vector<std::string> listing(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool has_temporary(const std::string& dir) {
  for (const std::string& n : listing(dir))
    if (n.find(".tmp.") != std::string::npos) return true;
  return false;
}

// A character device like /dev/null (1, 3) or /dev/full (1, 7): a scratch node made with
// mknod when the tests run as root (who could replace the real one), else the system's own
// node, which a process without root cannot replace
std::string device_node(const test::TempDir& dir, const std::string& name, unsigned major_no, unsigned minor_no,
                        const std::string& system_path) {
  if (::geteuid() != 0) return system_path;
  const std::string path = dir.file(name);
  REQUIRE(::mknod(path.c_str(), S_IFCHR | 0666, makedev(major_no, minor_no)) == 0);
  return path;
}

std::string quoted(const std::string& path) { return "'" + path + "'"; }

}  // namespace

TEST_CASE("outputs on character devices are written in place: /dev/null succeeds, /dev/full exits 2, the nodes stay") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string null_dev = device_node(dir, "null", 1, 3, "/dev/null");
  const std::string full_dev = device_node(dir, "full", 1, 7, "/dev/full");
  const test::Run ok = run_cli("render -q " + quoted(scene) + " -o " + quoted(null_dev) + " --png " + quoted(dir.file("p.png")));
  CHECK_MESSAGE(ok.exit_code == 0, ok.output);
  CHECK(type_of(null_dev) == S_IFCHR);
  CHECK(test::file_exists(dir.file("p.png")));
  const test::Run full = run_cli("render -q " + quoted(scene) + " -o " + quoted(full_dev));
  CHECK(full.exit_code == 2);
  CHECK(full.output.find("No space left on device") != std::string::npos);
  CHECK(type_of(full_dev) == S_IFCHR);
  // The machine's /dev/null itself (written in place, so the test cannot harm it)
  CHECK(run_cli("render -q " + quoted(scene) + " -o /dev/null").exit_code == 0);
  CHECK(type_of("/dev/null") == S_IFCHR);
  CHECK_FALSE(has_temporary(dir.path()));
}

TEST_CASE("FIFOs, sockets, directories and block devices as outputs are refused with exit 1 before rendering") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string fifo = dir.file("fifo.exr");
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  const std::string socket_path = dir.file("sock.exr");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof addr.sun_path - 1);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
  const std::string directory = dir.file("d.exr");
  std::filesystem::create_directory(directory);
  std::vector<std::pair<std::string, std::string>> cases{
      {fifo, "is a FIFO"}, {socket_path, "is a socket"}, {directory, "is a directory"}};
  if (::geteuid() == 0) {
    const std::string block = dir.file("block.exr");
    REQUIRE(::mknod(block.c_str(), S_IFBLK | 0600, makedev(7, 250)) == 0);
    cases.push_back({block, "is a block device"});
  }
  for (const auto& c : cases) {
    INFO(c.first);
    const mode_t before = type_of(c.first);
    // Refused before the renderer is made: a device failure (no ICD, exit 2) never happens
    const test::Run r = run_cli("render -q --backend opencl " + quoted(scene) + " -o " + quoted(c.first), "OCL_ICD_VENDORS=/none");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(c.second) != std::string::npos);
    CHECK(type_of(c.first) == before);
    // The PNG too
    CHECK(run_cli("render -q " + quoted(scene) + " -o " + quoted(dir.file("a.exr")) + " --png " + quoted(c.first)).exit_code == 1);
    CHECK_FALSE(test::file_exists(dir.file("a.exr")));
  }
  ::close(fd);
  CHECK_FALSE(has_temporary(dir.path()));
}

TEST_CASE("a symlink output is followed: its final target is replaced, the links stay links") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  std::filesystem::create_directory(dir.file("real"));
  const std::string target = dir.write("real/image.exr", "old");
  std::filesystem::create_symlink("real/image.exr", dir.file("one.exr"));
  std::filesystem::create_symlink("one.exr", dir.file("two.exr"));  // a chain of two
  const test::Run r = run_cli("render -q " + quoted(scene) + " -o " + quoted(dir.file("two.exr")));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  CHECK(type_of(dir.file("one.exr")) == S_IFLNK);
  CHECK(type_of(dir.file("two.exr")) == S_IFLNK);
  CHECK(read_exr(target).width() == 20);
  CHECK_FALSE(has_temporary(dir.path()));
  CHECK_FALSE(has_temporary(dir.file("real")));
  // A dangling link: its target is created
  std::filesystem::create_symlink("real/new.exr", dir.file("dangling.exr"));
  CHECK(run_cli("render -q " + quoted(scene) + " -o " + quoted(dir.file("dangling.exr"))).exit_code == 0);
  CHECK(type_of(dir.file("dangling.exr")) == S_IFLNK);
  CHECK(read_exr(dir.file("real/new.exr")).height() == 10);
}

TEST_CASE("an existing output keeps its mode and, where permitted, its owner") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string out = dir.write("keep.exr", "old");
  REQUIRE(::chmod(out.c_str(), 0640) == 0);
  const bool root = ::geteuid() == 0;
  if (root) REQUIRE(::chown(out.c_str(), 1234, 4321) == 0);
  REQUIRE(run_cli("render -q " + quoted(scene) + " -o " + quoted(out)).exit_code == 0);
  struct stat st {};
  REQUIRE(::stat(out.c_str(), &st) == 0);
  CHECK((st.st_mode & 07777) == 0640);
  if (root) {
    CHECK(st.st_uid == 1234u);
    CHECK(st.st_gid == 4321u);
  }
  CHECK(read_exr(out).width() == 20);
  // A new file gets what a normal create gives: 0666 less the umask
  const mode_t mask = ::umask(022);
  REQUIRE(run_cli("render -q " + quoted(scene) + " -o " + quoted(dir.file("new.exr"))).exit_code == 0);
  ::umask(mask);
  REQUIRE(::stat(dir.file("new.exr").c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0644);
}

TEST_CASE("an output that is an input (by device and inode) or another output is refused before rendering") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  // A raw volume with its scene: the outputs must not replace either
  std::string voxels(4 * 4 * 4, '\x80');
  const std::string raw = dir.write("v.raw", voxels);
  const std::string raw_scene =
      dir.write("v.raw.json", R"({"volume": {"file": "v.raw", "dims": [4, 4, 4], "dtype": "uint8"}, "camera": {"width": 8, "height": 8}})");
  REQUIRE(::link(scene.c_str(), dir.file("hard.json").c_str()) == 0);
  std::filesystem::create_symlink("s.json", dir.file("soft.json"));
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases{
      {"render -q " + quoted(scene) + " -o " + quoted(scene), "is the input"},
      {"render -q " + quoted(scene) + " -o " + quoted(dir.file("hard.json")), "is the input"},
      {"render -q " + quoted(scene) + " -o " + quoted(dir.file("soft.json")), "is the input"},
      {"render -q " + quoted(scene) + " -o " + quoted(dir.path() + "/./s.json"), "is the input"},
      {"render -q " + quoted(raw_scene) + " -o " + quoted(raw), "is the input"},
      {"render -q " + quoted(raw_scene) + " -o " + quoted(dir.file("x.exr")) + " --png " + quoted(raw), "is the input"},
      {"render -q " + quoted(scene) + " -o " + quoted(dir.file("a.exr")) + " --png " + quoted(dir.file("a.exr")),
       "is also the output of -o"},
      {"render -q " + quoted(scene) + " -o " + quoted(dir.file("a.exr")) + " --png " + quoted(dir.path() + "/../" +
       std::filesystem::path(dir.path()).filename().string() + "/a.exr"), "is also the output of -o"},
      {"convert " + quoted(scene) + " " + quoted(scene), "is the input"},
      {"convert " + quoted(raw_scene) + " " + quoted(raw), "is the input"},
  };
  for (const Case& c : cases) {
    INFO(c.args);
    const test::Run r = run_cli(c.args);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(c.message) != std::string::npos);
  }
  // A slice of a DICOM series read as a directory
  const std::filesystem::path series = std::filesystem::path(test::source_dir()) / "tests/data/dicom/ct_int16";
  std::filesystem::copy(series, dir.file("ct"));
  const std::string slice_before = test::read_file(dir.file("ct/IM_0003"));
  const test::Run dicom = run_cli("render -q " + quoted(dir.file("ct")) + " -o " + quoted(dir.file("ct/IM_0003")));
  CHECK(dicom.exit_code == 1);
  CHECK(dicom.output.find("is the input") != std::string::npos);
  CHECK(test::read_file(dir.file("ct/IM_0003")) == slice_before);
  CHECK(test::read_file(scene) == kScene);
  CHECK(test::read_file(raw) == voxels);
  CHECK_FALSE(test::file_exists(dir.file("a.exr")));
  CHECK_FALSE(has_temporary(dir.path()));
}

TEST_CASE("several outputs are one transaction: when one fails, none is replaced") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string exr = dir.write("a.exr", "old exr");
  // The PNG's device fails at commit, before any rename: the EXR stays as it was
  const std::string full_dev = device_node(dir, "full", 1, 7, "/dev/full");
  const test::Run r = run_cli("render -q " + quoted(scene) + " -o " + quoted(exr) + " --png " + quoted(full_dev));
  CHECK(r.exit_code == 2);
  CHECK(test::read_file(exr) == "old exr");
  // convert .raw: the sidecar's place is a directory, refused before the voxels are written
  const std::string raw = dir.write("out.raw", "old raw");
  std::filesystem::create_directory(dir.file("out.raw.json"));
  const test::Run c = run_cli("convert " + quoted(scene) + " " + quoted(raw));
  CHECK(c.exit_code == 1);
  CHECK(c.output.find("out.raw.json' is a directory") != std::string::npos);
  CHECK(test::read_file(raw) == "old raw");
  CHECK_FALSE(has_temporary(dir.path()));
}

TEST_CASE("SIGINT or SIGTERM during a write removes every temporary, leaves the targets and ends by the signal") {
  for (int sig : {SIGTERM, SIGINT}) {
    INFO("signal ", sig);
    test::TempDir dir;
    const std::string a = dir.write("a.exr", "old a");
    const std::string b = dir.file("b.png");
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      ::signal(sig, SIG_DFL);
      try {
        io::OutputFiles files({{a, "-o"}, {b, "--png"}});
        files.write(0, [](const std::string& temp) { std::ofstream(temp) << "new a"; });
        files.write(1, [&](const std::string& temp) {
          std::ofstream(temp) << "half of b";
          ::raise(sig);  // the handler removes both temporaries and re-raises
        });
        files.commit();
      } catch (...) {
      }
      ::_exit(99);  // reached only if the signal did not end the process
    }
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(WIFSIGNALED(status));
    if (WIFSIGNALED(status)) CHECK(WTERMSIG(status) == sig);
    CHECK(test::read_file(a) == "old a");
    CHECK(listing(dir.path()) == std::vector<std::string>{"a.exr"});
  }
}

TEST_CASE("only regular files are opened for reading: FIFOs as scenes, volumes, raw data and EXRs fail at once") {
  test::TempDir dir;
  for (const char* name : {"scene.json", "v.nrrd", "v.nii.gz", "v.dcm", "data.raw", "image.exr"})
    REQUIRE(::mkfifo(dir.file(name).c_str(), 0644) == 0);
  const std::string raw_scene =
      dir.write("raw.json", R"({"volume": {"file": "data.raw", "dims": [4, 4, 4], "dtype": "uint8"}})");
  const std::string exr = dir.file("real.exr");
  write_exr(Image(2, 2), exr);
  // (a FIFO that were opened would block: timeout turns a hang into exit 124)
  const std::vector<std::pair<std::string, std::string>> cases{
      {"render -q " + quoted(dir.file("scene.json")), "scene file '" + dir.file("scene.json") + "' is a FIFO"},
      {"info " + quoted(dir.file("v.nrrd")), "is a FIFO"},
      {"info " + quoted(dir.file("v.nii.gz")), "is a FIFO"},
      {"info " + quoted(dir.file("v.dcm")), "not a regular file"},
      {"render -q " + quoted(raw_scene), "is a FIFO"},
      {"diff " + quoted(dir.file("image.exr")) + " " + quoted(exr), "is a FIFO"},
      {"render -q " + quoted("/dev/zero"), "is a character device"},
  };
  for (const auto& c : cases) {
    INFO(c.first);
    const test::Run r = run_cli(c.first, "timeout 30");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find(c.second) != std::string::npos);
  }
}

TEST_CASE("a scene on standard input: 'render -' and 'info -'; a scene over 16 MiB is refused unread") {
  test::TempDir dir;
  const std::string scene = dir.write("s.json", kScene);
  const std::string out = dir.file("stdin.exr");
  const test::Run r = run_cli("render -q - -o " + quoted(out), "cat " + quoted(scene) + " |");
  CHECK_MESSAGE(r.exit_code == 0, r.output);
  CHECK(read_exr(out).width() == 20);
  const test::Run info = run_cli("info -", "echo '{\"camera\": {\"width\": 7}}' |");
  CHECK(info.exit_code == 0);
  CHECK(info.output.find("standard input") != std::string::npos);
  const test::Run bad = run_cli("info -", "echo '{' |");
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("standard input: invalid JSON") != std::string::npos);
  // 17 MiB of spaces around {}: refused from its size, and on standard input after 16 MiB
  const std::string big = dir.write("big.json", "{" + std::string(std::size_t(17) << 20, ' ') + "}");
  const test::Run file = run_cli("info " + quoted(big));
  CHECK(file.exit_code == 1);
  CHECK(file.output.find("more than the 16777216 a scene may have") != std::string::npos);
  const test::Run piped = run_cli("info -", "cat " + quoted(big) + " |");
  CHECK(piped.exit_code == 1);
  CHECK(piped.output.find("at most 16777216 bytes") != std::string::npos);
}

namespace {

std::vector<std::uint8_t> gzip_bytes(const std::vector<std::uint8_t>& data) {
  const std::string z = test::gzip(std::string(data.begin(), data.end()), 1);
  return {z.begin(), z.end()};
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

std::vector<std::uint8_t> file_bytes(const std::string& path) {
  const std::string s = test::read_file(path);
  return {s.begin(), s.end()};
}

Volume ramp(std::uint64_t n) {
  Volume v(DataType::uint8, Grid{{n, n, n}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t k = 0; k < n; ++k)
    for (std::uint64_t j = 0; j < n; ++j)
      for (std::uint64_t i = 0; i < n; ++i) v.set_value(i, j, k, double((i + 3 * j + 5 * k) % 256));
  return v;
}

}  // namespace

TEST_CASE("a gzip bomb: a .nii.gz declaring 4^3 voxels then 64 MiB more inflates only what its header declares") {
  test::TempDir dir;
  const std::string nii = dir.file("small.nii");
  io::write_volume_file(ramp(4), nii);
  std::vector<std::uint8_t> bytes = file_bytes(nii);
  const std::size_t declared = bytes.size();  // 352 + 64
  bytes.resize(declared + (std::size_t(64) << 20), 0);
  const std::string bomb = dir.file("bomb.nii.gz");
  write_bytes(bomb, gzip_bytes(bytes));
  CHECK(std::filesystem::file_size(bomb) < (std::size_t(1) << 20));
  const std::string expected = "decode to more than the " + std::to_string(declared) + " bytes the header declares";
  CHECK_THROWS_WITH_AS(io::read_volume_file(bomb, nullptr), doctest::Contains(expected.c_str()), InputError);
  // Under a 1 MiB budget the refusal is the same: the 64 MiB were never allocated
  const test::Run r = run_cli("info " + quoted(bomb), "VOLCAST_MAX_MEMORY_BYTES=1048576");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("decode to more than") != std::string::npos);
  // The same file in two gzip members (as `cat a.gz b.gz` writes) reads back whole
  const std::vector<std::uint8_t> good = file_bytes(nii);
  std::vector<std::uint8_t> two = gzip_bytes({good.begin(), good.begin() + 200});
  const std::vector<std::uint8_t> second = gzip_bytes({good.begin() + 200, good.end()});
  two.insert(two.end(), second.begin(), second.end());
  write_bytes(dir.file("two.nii.gz"), two);
  const Volume back = io::read_volume_file(dir.file("two.nii.gz"), nullptr);
  CHECK(back.value(3, 2, 1) == double((3 + 6 + 5) % 256));
}

TEST_CASE("NRRD gzip data in concatenated members read as one stream") {
  test::TempDir dir;
  const Volume v = ramp(8);
  const std::vector<std::uint8_t> voxels(reinterpret_cast<const std::uint8_t*>(v.data()),
                                         reinterpret_cast<const std::uint8_t*>(v.data()) + v.size_bytes());
  std::vector<std::uint8_t> data = gzip_bytes({voxels.begin(), voxels.begin() + 100});
  const std::vector<std::uint8_t> rest = gzip_bytes({voxels.begin() + 100, voxels.end()});
  data.insert(data.end(), rest.begin(), rest.end());
  const std::string header = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: gzip\n\n";
  std::vector<std::uint8_t> file(header.begin(), header.end());
  file.insert(file.end(), data.begin(), data.end());
  write_bytes(dir.file("v.nrrd"), file);
  const Volume back = io::read_volume_file(dir.file("v.nrrd"), nullptr);
  for (std::uint64_t i : {0ull, 99ull, 100ull, 101ull, 511ull})
    CHECK(back.value(i % 8, i / 8 % 8, i / 64) == v.value(i % 8, i / 8 % 8, i / 64));
}

TEST_CASE("an EXR header declaring 20000x20000 pixels is refused from the header, within the memory budget") {
  test::TempDir dir;
  const std::string small = dir.file("small.exr");
  write_exr(Image(4, 4), small);
  // Patch the data window (box2i: xMin, yMin, xMax, yMax) to 20000 x 20000
  std::string bytes = test::read_file(small);
  const std::string key("dataWindow\0box2i\0", 17);
  const std::size_t at = bytes.find(key);
  REQUIRE(at != std::string::npos);
  const std::int32_t corner = 19999;
  std::memcpy(&bytes[at + key.size() + 4 + 8], &corner, 4);
  std::memcpy(&bytes[at + key.size() + 4 + 12], &corner, 4);
  const std::string big = dir.write("big.exr", bytes);
  const test::Run r = run_cli("diff " + quoted(big) + " " + quoted(small), "VOLCAST_MAX_MEMORY_BYTES=100000000");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("it is 20000 x 20000 pixels; volcast reads and writes EXRs of 1 to 65536") != std::string::npos);
  // An attribute declaring 1.6 GB in a small file (OpenEXR's Header::readFrom allocated it:
  // fuzz_exr) is refused by OpenEXRCore's header check
  {
    std::string a = test::read_file(small);
    const std::string ckey("compression\0compression\0", 24);
    const std::size_t c = a.find(ckey);
    REQUIRE(c != std::string::npos);
    const std::int32_t declared = 1634231040;
    std::memcpy(&a[c + ckey.size()], &declared, 4);
    CHECK_THROWS_WITH_AS(read_exr(dir.write("attribute.exr", a)),
                         doctest::Contains("Attribute 'compression': Invalid size 1634231040"), InputError);
  }
  // Beyond 65536 a side is refused whatever the budget
  const std::int32_t huge = 1 << 20;
  std::memcpy(&bytes[at + key.size() + 4 + 8], &huge, 4);
  CHECK_THROWS_WITH_AS(read_exr(dir.write("huge.exr", bytes)), doctest::Contains("1 to 65536 on each side"), InputError);
}

namespace {
// AddressSanitizer reserves terabytes of address space for its shadow memory, so a CLI
// built with it cannot start under ulimit -v
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif
}  // namespace

TEST_CASE("the memory budget honours ulimit -v and counts the image buffers") {
  test::TempDir dir;
  // 1.7 GB of generated voxels under a 1 GB address-space limit: refused with the limit named
  if (!kAddressSanitizer) {
    const std::string big =
        dir.write("big.json", R"({"volume": {"generator": "sphere", "dims": [1200, 1200, 1200], "dtype": "uint8"}})");
    const test::Run r = run_cli("render -q --backend scalar " + quoted(big) + " -o " + quoted(dir.file("x.exr")),
                                "ulimit -v 1000000;");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("address-space limit (ulimit -v)") != std::string::npos);
  }
  // A 65536 x 4096 image needs 5.4 GB of image buffers: counted before rendering
  const std::string scene = dir.write("s.json", kScene);
  const test::Run image = run_cli("render -q --backend scalar --size 65536x4096 " + quoted(scene) + " -o " +
                                      quoted(dir.file("y.exr")),
                                  "VOLCAST_MAX_MEMORY_BYTES=1000000000");
  CHECK(image.exit_code == 1);
  CHECK(image.output.find("the frame (a 65536x4096 image): needs 5368709120 bytes") != std::string::npos);
  CHECK_FALSE(test::file_exists(dir.file("y.exr")));
}

TEST_CASE("a rendered image with a non-finite value is an error naming the count and the first pixel") {
  Image img(3, 2);
  CHECK_NOTHROW(check_finite_image(img, "test"));  // (+inf depth is "nothing found", not an error)
  img.pixel(2, 1)[1] = std::numeric_limits<float>::quiet_NaN();
  img.pixel(0, 0)[3] = std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH_AS(check_finite_image(img, "test"),
                       doctest::Contains("2 non-finite values (NaN or infinity); the first at pixel (0, 0), A = inf"),
                       RuntimeError);
  Image depth(2, 2);
  depth.depth(1, 1) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH_AS(check_finite_image(depth, "test"), doctest::Contains("pixel (1, 1), Z = nan"), RuntimeError);
  // Negative ones too (the first pass tests the exponent bits whatever the sign)
  Image negative(2, 2);
  negative.depth(0, 1) = -std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH_AS(check_finite_image(negative, "test"), doctest::Contains("pixel (0, 1), Z = nan"), RuntimeError);
  negative.depth(0, 1) = -std::numeric_limits<float>::infinity();  // a depth may be infinite
  CHECK_NOTHROW(check_finite_image(negative, "test"));
  negative.pixel(1, 0)[0] = -std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH_AS(check_finite_image(negative, "test"), doctest::Contains("pixel (1, 0), R = -inf"), RuntimeError);
}

TEST_CASE("volcast diff counts a NaN as a difference beyond any --max-abs") {
  test::TempDir dir;
  Image a(2, 2), b(2, 2);
  b.pixel(1, 0)[0] = std::numeric_limits<float>::quiet_NaN();
  write_exr(a, dir.file("a.exr"));
  write_exr(b, dir.file("b.exr"));
  const ImageDiff d = diff_images(a, b);
  CHECK(d.non_finite == 1);
  CHECK(d.max_abs == std::numeric_limits<double>::infinity());
  const test::Run r = run_cli("diff " + quoted(dir.file("a.exr")) + " " + quoted(dir.file("b.exr")) + " --max-abs 1e30");
  CHECK(r.exit_code == 3);
  CHECK(r.output.find("non-finite 1 channels") != std::string::npos);
  CHECK(run_cli("diff " + quoted(dir.file("a.exr")) + " " + quoted(dir.file("a.exr")) + " --max-abs 0").exit_code == 0);
}

TEST_CASE("a single-slice volume is refused at render with the reason; info and convert still read it") {
  test::TempDir dir;
  const std::string scene =
      dir.write("slice.json", R"({"volume": {"generator": "sphere", "dims": [16, 16, 1], "dtype": "uint8"}})");
  for (const char* backend : {"scalar", "auto"}) {
    const test::Run r = run_cli(std::string("render -q --backend ") + backend + " " + quoted(scene) + " -o " +
                                quoted(dir.file("x.exr")));
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("volume.dims[2]: the volume has one voxel along z") != std::string::npos);
  }
  CHECK_FALSE(test::file_exists(dir.file("x.exr")));
  CHECK(run_cli("info " + quoted(scene)).exit_code == 0);
}

TEST_CASE("a DICOM series with a broken link or a FIFO among its slices is an error naming it") {
  test::TempDir dir;
  const std::filesystem::path series = std::filesystem::path(test::source_dir()) / "tests/data/dicom/ct_int16";
  REQUIRE(std::filesystem::is_directory(series));
  std::filesystem::copy(series, dir.file("ct"));
  CHECK(io::read_volume_file(dir.file("ct"), nullptr).dims() == io::read_volume_file(series.string(), nullptr).dims());
  std::filesystem::create_symlink("gone.dcm", dir.file("ct/zz_lost.dcm"));
  CHECK_THROWS_WITH_AS(io::read_volume_file(dir.file("ct"), nullptr),
                       doctest::Contains("'zz_lost.dcm' is a symbolic link to a missing file"), InputError);
  std::filesystem::remove(dir.file("ct/zz_lost.dcm"));
  REQUIRE(::mkfifo(dir.file("ct/zz_fifo").c_str(), 0644) == 0);
  CHECK_THROWS_WITH_AS(io::read_volume_file(dir.file("ct"), nullptr), doctest::Contains("'zz_fifo' is not a regular file"),
                       InputError);
  std::filesystem::remove(dir.file("ct/zz_fifo"));
  // A slice that cannot be opened (only without root, who reads any file)
  if (::geteuid() != 0) {
    const std::string first = listing(dir.file("ct")).front();
    REQUIRE(::chmod(dir.file("ct/" + first).c_str(), 0) == 0);
    CHECK_THROWS_WITH_AS(io::read_volume_file(dir.file("ct"), nullptr), doctest::Contains("cannot open it"), InputError);
  }
}

TEST_CASE("duplicate JSON keys are errors naming the key path and both positions") {
  CHECK_THROWS_WITH_AS(parse_scene(R"({"render": {"step": 1, "step": 2}})", "d.json", ""),
                       doctest::Contains("d.json: render.step: the key appears twice, at byte 12 (line 1) and at byte 23"),
                       InputError);
  CHECK_THROWS_WITH_AS(parse_scene("{\"lights\": [{\"type\": \"point\"},\n {\"type\": \"point\", \"ty\\u0070e\": \"point\"}]}",
                                   "l.json", ""),
                       doctest::Contains("lights[1].type: the key appears twice"), InputError);
  CHECK_THROWS_WITH_AS(parse_scene(R"({"camera": {}, "camera": {}})", "c.json", ""), doctest::Contains("c.json: camera: "),
                       InputError);
  // The same key in different objects, and strings that look like keys, are fine
  CHECK_NOTHROW(parse_scene(R"({"camera": {"width": 4, "height": 4}, "render": {"step": 1, "background": [0, 0, 0]},
                               "lights": [{"type": "directional", "direction": [0, 0, 1]}, {"type": "directional", "direction": [1, 0, 0]}]})",
                            "ok.json", ""));
  // A NUL byte ended nlohmann's input: "{}\0..." parsed as {} (found by fuzz_render)
  CHECK_THROWS_WITH_AS(parse_scene(std::string("{}\0{\"camera\": 1}", 16), "nul.json", ""),
                       doctest::Contains("nul.json: invalid JSON at byte 2: a NUL byte"), InputError);
  Scene s = default_scene();
  CHECK_THROWS_WITH_AS(update_scene(s, R"({"render": {"step": 1, "step": 2}})", "update"),
                       doctest::Contains("update: render.step: the key appears twice"), InputError);
}

TEST_CASE("camera lengths are computed without overflow; an error on a defaulted value says it was the default") {
  Scene s = parse_scene(R"({"camera": {"eye": [1e200, 0, 0], "center": [0, 0, 0], "up": [0, 0, 1]}})", "far.json", "");
  CHECK_NOTHROW(s.camera.validate());
  CHECK(std::abs(s.camera.w().x - 1) < 1e-15);
  CHECK_THROWS_WITH_AS(parse_scene(R"({"camera": {"eye": [1e308, 0, 0], "center": [-1e308, 0, 0]}})", "x.json", ""),
                       doctest::Contains("camera.eye: eye - center overflows double"), InputError);
  // A float32 volume over +-3e38 with the default transfer function: float renderers refuse
  // its span, and say the transfer function was volcast's default
  Volume v(DataType::float32, Grid{{4, 4, 4}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t i = 0; i < 64; ++i) v.set_value(i % 4, i / 4 % 4, i / 16, i % 2 ? 3e38 : -3e38);
  Scene wide = make_scene(std::make_shared<const Volume>(std::move(v)), R"({"camera": {"width": 4, "height": 4}})");
  wide.render.precision = Precision::float32;
  CHECK_THROWS_WITH_AS(make_scalar_renderer()->render(wide),
                       doctest::Contains("(the scene does not set 'transfer': this is volcast's default"), InputError);
  wide.render.precision = Precision::float64;
  CHECK_NOTHROW(make_scalar_renderer()->render(wide));
}

TEST_CASE("the memory cgroup's room is read from cgroup v2 and v1 files, in the process's cgroup or at the root") {
  test::TempDir root;
  auto put = [&](const std::string& rel, const std::string& text) {
    std::filesystem::create_directories(std::filesystem::path(root.file(rel)).parent_path());
    root.write(rel, text);
  };
  // No files: no limit
  CHECK(cgroup_room(root.path()) == 0);
  // v2, the process's own cgroup
  put("proc/self/cgroup", "0::/user.slice/job\n");
  put("sys/fs/cgroup/user.slice/job/memory.max", "1000000\n");
  put("sys/fs/cgroup/user.slice/job/memory.current", "400000\n");
  CHECK(cgroup_room(root.path()) == 600000);
  // "max" means none; used beyond the limit leaves 1 (none, not unlimited)
  put("sys/fs/cgroup/user.slice/job/memory.max", "max\n");
  CHECK(cgroup_room(root.path()) == 0);
  put("sys/fs/cgroup/user.slice/job/memory.max", "300000\n");
  CHECK(cgroup_room(root.path()) == 1);
  // v1 in a container: the memory controller's own path is not mounted, its root is
  test::TempDir v1;
  std::filesystem::create_directories(v1.file("proc/self"));
  v1.write("proc/self/cgroup", "4:memory:/process_api/abc\n0::/\n");
  std::filesystem::create_directories(v1.file("sys/fs/cgroup/memory"));
  v1.write("sys/fs/cgroup/memory/memory.limit_in_bytes", "2147483648\n");
  v1.write("sys/fs/cgroup/memory/memory.usage_in_bytes", "147483648\n");
  CHECK(cgroup_room(v1.path()) == 2000000000);
  // v1's "no limit" is a huge number
  v1.write("sys/fs/cgroup/memory/memory.limit_in_bytes", "9223372036854771712\n");
  CHECK(cgroup_room(v1.path()) == 0);
}

TEST_CASE("a broken invariant is an internal error naming the file, the line and both values") {
  CHECK_NOTHROW(VOLCAST_CHECK_EQ(2 + 2, 4));
  CHECK_THROWS_WITH_AS(VOLCAST_CHECK_EQ(1 + 1, 3), doctest::Contains("1 + 1 == 3 failed (2 vs 3)"), RuntimeError);
  CHECK_THROWS_WITH_AS(VOLCAST_CHECK(1 > 2), doctest::Contains("test_faults.cpp"), RuntimeError);
  CHECK_THROWS_WITH_AS(VOLCAST_UNREACHABLE("x"), doctest::Contains("internal error"), RuntimeError);
  // A value outside an enumeration reaches the marker instead of a silent sentinel
  CHECK_THROWS_WITH_AS(to_string(static_cast<DataType>(77)), doctest::Contains("unreachable"), RuntimeError);
}

TEST_CASE("tiny shadow steps and lengths float cannot hold are errors, not hangs") {
  Scene s = test::homogeneous_scene(Grid{{9, 9, 9}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.2});
  s.camera = test::looking_down({4, 4, 4}, 20, 4, 2, 2);
  Light light;
  light.position = {4, 4, 30};
  s.lights = {light};
  s.render.shadows = true;
  s.render.shadow_step = 1e-13;
  CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains("render.shadow_step"), InputError);
  // Spacing 1e-50 is fine in double, not in float
  Scene t = test::homogeneous_scene(Grid{{9, 9, 9}, {1e-50, 1e-50, 1e-50}, {0, 0, 0}}, {1, 1, 1, 0.2}, 1e-50);
  t.camera = test::looking_down({4e-50, 4e-50, 4e-50}, 1e-48, 4e-50, 2, 2);
  t.render.step = 1e-50;
  CHECK_NOTHROW(test::render_scalar(t));
  t.render.precision = Precision::float32;
  CHECK_THROWS_WITH_AS(test::render_scalar(t), doctest::Contains("[1e-30, 1e30]"), InputError);
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(t), doctest::Contains("[1e-30, 1e30]"), InputError);
  }
}

TEST_CASE("control points float cannot hold are refused by the float renderers") {
  Scene s = test::homogeneous_scene(Grid{{4, 4, 4}, {1, 1, 1}, {0, 0, 0}}, {1, 1, 1, 0.3});
  s.transfer = TransferFunction::from_points({{-1, {1, 1, 1, 0}}, {1e-50, {1, 1, 1, 0}}, {1e-50, {1, 1, 1, 0.5}},
                                              {2, {1, 1, 1, 0.5}}});
  s.camera.width = s.camera.height = 2;
  s.render.precision = Precision::float64;
  CHECK_NOTHROW(test::render_scalar(s));  // double holds 1e-50
  s.render.precision = Precision::float32;
  try {
    test::render_scalar(s);
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("transfer.points[1]") != std::string::npos);
    CHECK(std::string(e.what()).find("normal range") != std::string::npos);
  }
  for (const DeviceInfo& d : test::devices_under_test()) {
    OpenClOptions o;
    o.device = std::to_string(d.index);
    CHECK_THROWS_AS(make_opencl_renderer(o)->render(s), InputError);
  }
}

TEST_CASE("inputs that used to render NaN or infinity are refused on every backend with the bound in the message") {
  // Each of issue 19's findings: the key named, the bound stated; never a non-finite image
  struct Case {
    const char* json;
    const char* message;
  };
  const char* sphere = R"({"volume": {"generator": "sphere", "dims": [16, 16, 16], "dtype": "uint8", "value": 200},
    "camera": {"width": 12, "height": 8}, )";
  const Case cases[] = {
      {R"("lights": [{"type": "directional", "direction": [0, 0, -1]}], "material": {"roughness": 1e-19}})",
       "material.roughness: the specular term ks D / (pi 1e-4) could reach"},
      {R"("transfer": {"points": [[0, 0, 0, 0, 0], [200, 1e308, 1e308, 1e308, 0.5]]}})",
       "transfer.points[1]: the colour could reach 1e+308"},
      {R"("lights": [{"type": "directional", "direction": [0, 0, -1], "intensity": [1e300, 1e300, 1e300]}]})",
       "lights[0].intensity"},
      {R"("ambient": [1e300, 1e300, 1e300], "lights": [{"type": "directional", "direction": [0, 0, -1]}]})",
       "ambient: ka x ambient x colour could reach"},
      {R"("render": {"background": [1e31, 0, 0]}})", "render.background"},
  };
  for (const Case& c : cases) {
    Scene s = parse_scene(std::string(sphere) + c.json, "nan.json", "");
    INFO(c.json);
    for (Precision p : {Precision::float64, Precision::float32}) {
      s.render.precision = p;
      CHECK_THROWS_WITH_AS(test::render_scalar(s), doctest::Contains(c.message), InputError);
    }
    for (const DeviceInfo& d : test::devices_under_test()) {
      OpenClOptions o;
      o.device = std::to_string(d.index);
      CHECK_THROWS_WITH_AS(make_opencl_renderer(o)->render(s), doctest::Contains(c.message), InputError);
    }
  }
  // Just inside the bounds: every backend renders, finite
  Scene ok = parse_scene(std::string(sphere) + R"("lights": [{"type": "directional", "direction": [0, 0, -1], "intensity": [1e20, 1e20, 1e20]}],
    "material": {"roughness": 1e-3}, "transfer": {"points": [[0, 0, 0, 0, 0], [200, 1e6, 1e6, 1e6, 0.5]]}})", "ok.json", "");
  for (const test::Rendered& r : test::render_everywhere(ok)) {
    INFO(r.backend);
    CHECK(test::all_finite(r.image));
  }
  // Values: a float32 volume spanning +-3e38 overflows float's divisions (max - min), and
  // the average mode's value x length integral; the double oracle holds them
  Volume wide(DataType::float32, Grid{{4, 4, 4}, {1, 1, 1}, {0, 0, 0}});
  for (std::uint64_t i = 0; i < 64; ++i) wide.set_value(i % 4, i / 4 % 4, i / 16, i % 2 ? 3e38 : -3e38);
  Scene w = make_scene(std::make_shared<const Volume>(std::move(wide)),
                       R"({"camera": {"width": 4, "height": 4}, "render": {"mode": "average"}})");
  w.render.precision = Precision::float32;
  CHECK_THROWS_WITH_AS(test::render_scalar(w), doctest::Contains("beyond float's largest value"), InputError);
  w.render.precision = Precision::float64;
  CHECK(test::all_finite(test::render_scalar(w).image));
}

}  // TEST_SUITE
