// NIfTI-1 (.nii, .nii.gz): headers written here and by nibabel read with exact grids and
// values; every bad header is an InputError naming the file and the field's byte offset.
#include <doctest/doctest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "support/devices.h"
#include "support/in_place.h"
#include "support/readers.h"
#include "support/temp_dir.h"
#include "volcast/error.h"

using namespace volcast;

TEST_SUITE("nifti") {

namespace {

// A NIfTI-1 single file built field by field at the standard byte offsets
class NiftiFile {
 public:
  explicit NiftiFile(bool big = false) : big_(big), bytes_(352, '\0') {
    put<std::int32_t>(0, 348);
    std::memcpy(&bytes_[344], "n+1\0", 4);
    put<float>(108, 352);  // vox_offset
  }
  template <class T>
  NiftiFile& put(std::size_t offset, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    const std::uint16_t one = 1;
    const bool host_little = *reinterpret_cast<const std::uint8_t*>(&one) == 1;
    if (big_ == host_little) std::reverse(b, b + sizeof(T));
    if (bytes_.size() < offset + sizeof(T)) bytes_.resize(offset + sizeof(T), '\0');
    std::memcpy(&bytes_[offset], b, sizeof(T));
    return *this;
  }
  NiftiFile& dims(int nx, int ny, int nz) {
    put<std::int16_t>(40, 3).put<std::int16_t>(42, std::int16_t(nx)).put<std::int16_t>(44, std::int16_t(ny));
    return put<std::int16_t>(46, std::int16_t(nz));
  }
  NiftiFile& type(int code, int bitpix) { return put<std::int16_t>(70, std::int16_t(code)).put<std::int16_t>(72, std::int16_t(bitpix)); }
  NiftiFile& spacing(float x, float y, float z) { return put<float>(80, x).put<float>(84, y).put<float>(88, z); }
  // sform rows: diag(sx, sy, sz), offset (ox, oy, oz)
  NiftiFile& sform(float sx, float sy, float sz, float ox, float oy, float oz) {
    put<std::int16_t>(254, 2);
    const float rows[3][4] = {{sx, 0, 0, ox}, {0, sy, 0, oy}, {0, 0, sz, oz}};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) put<float>(280 + 16 * std::size_t(r) + 4 * std::size_t(c), rows[r][c]);
    return *this;
  }
  // A general sform: world = rows * (i, j, k, 1)
  NiftiFile& sform_rows(const float (&rows)[3][4]) {
    put<std::int16_t>(254, 2);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) put<float>(280 + 16 * std::size_t(r) + 4 * std::size_t(c), rows[r][c]);
    return *this;
  }
  template <class T>
  NiftiFile& voxel(T v) {
    const std::size_t at = bytes_.size();
    return put<T>(at, v);
  }
  std::string& bytes() { return bytes_; }

 private:
  bool big_;
  std::string bytes_;
};

std::string write_gz(const std::string& path, const std::string& content) {
  gzFile f = gzopen(path.c_str(), "wb9");
  REQUIRE(f != nullptr);
  REQUIRE(gzwrite(f, content.data(), unsigned(content.size())) == int(content.size()));
  REQUIRE(gzclose(f) == Z_OK);
  return path;
}

std::string error_of(const std::string& path) { return test::error_of([](const std::string& p, std::vector<std::string>* w) { return io::read_nifti(p, w); }, path); }

// A valid 2 x 2 x 1 uint8 file
NiftiFile small() {
  NiftiFile f;
  f.dims(2, 2, 1).type(2, 8).spacing(1, 1, 1);
  for (int i = 0; i < 4; ++i) f.voxel<std::uint8_t>(std::uint8_t(i));
  return f;
}

}  // namespace

TEST_CASE("a NIfTI int16 with scl_slope and an sform reads as scaled float32 with a warning") {
  test::TempDir dir;
  NiftiFile f;
  f.dims(3, 2, 2).type(4, 16).spacing(0.5f, 1.5f, 2).sform(0.5f, 1.5f, 2, 10, -20, 30);
  f.put<float>(112, 2.0f).put<float>(116, -1.0f);  // scl_slope, scl_inter
  // stored(i, j, k) = 1000 i - 10 j + k - 300
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) f.voxel<std::int16_t>(std::int16_t(1000 * i - 10 * j + k - 300));
  const std::string path = dir.write("s.nii", f.bytes());
  std::vector<std::string> warnings;
  const Volume v = io::read_nifti(path, &warnings);
  CHECK(v.type() == DataType::float32);
  CHECK(v.dims() == Dims{3, 2, 2});
  CHECK(v.spacing() == Vec3d(0.5, 1.5, 2));
  CHECK(v.origin() == Vec3d(10, -20, 30));
  // -> value = 2 * stored - 1: at (2, 1, 1) 2 * (2000 - 10 + 1 - 300) - 1 = 3381
  CHECK(v.value(2, 1, 1) == 3381);
  CHECK(v.value(0, 0, 0) == -601);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("scl_slope 2") != std::string::npos);
  CHECK(warnings[0].find("float32") != std::string::npos);
}

TEST_CASE("a gzipped big-endian float32 .nii.gz with an identity qform reads exact values and origin") {
  test::TempDir dir;
  NiftiFile f(true);
  f.dims(4, 3, 2).type(16, 32).spacing(0.25f, 0.5f, 4);
  f.put<std::int16_t>(252, 1).put<float>(76, 1.0f);                               // qform_code, qfac
  f.put<float>(268, -1.5f).put<float>(272, 2.5f).put<float>(276, 100.0f);         // qoffset
  f.put<float>(112, 1.0f);                                                         // slope 1, inter 0: none
  f.put<std::int16_t>(40, 4).put<std::int16_t>(48, 1);                             // dim[0] 4, dim[4] 1
  f.put<float>(108, 368);                                                          // an extension's room
  f.bytes().resize(368, '\0');
  for (int i = 0; i < 24; ++i) f.voxel<float>(0.5f * float(i) - 4);
  const std::string path = write_gz(dir.file("g.nii.gz"), f.bytes());
  std::vector<std::string> warnings;
  const Volume v = io::read_nifti(path, &warnings);
  CHECK(warnings.empty());
  CHECK(v.type() == DataType::float32);
  CHECK(v.dims() == Dims{4, 3, 2});
  CHECK(v.spacing() == Vec3d(0.25, 0.5, 4));
  CHECK(v.origin() == Vec3d(-1.5, 2.5, 100));
  // -> index 3 + 4 * (2 + 3 * 1) = 23: 0.5 * 23 - 4
  CHECK(v.value(3, 2, 1) == 7.5);
  CHECK(v.value(1, 0, 0) == -3.5);
  // The same file through read_volume_file
  CHECK(io::read_volume_file(path, nullptr).dims() == Dims{4, 3, 2});
}

TEST_CASE("a flipped or permuted NIfTI sform or qform reorders the voxels, each at its world position") {
  test::TempDir dir;
  // file voxel (i, j, k) = i + 10 j + 100 k over 3 x 2 x 2, in the file's frame (RAS, verbatim)
  const auto value = [](int i, int j, int k) { return i + 10 * j + 100 * k; };
  auto file = [&](float sx, float sy, float sz) {
    NiftiFile f;
    f.dims(3, 2, 2).type(2, 8).spacing(sx, sy, sz);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 3; ++i) f.voxel<std::uint8_t>(std::uint8_t(value(i, j, k)));
    return f;
  };
  auto read = [&](NiftiFile& f, std::vector<std::string>& warnings) {
    return io::read_nifti(dir.write("o.nii", f.bytes()), &warnings);
  };
  SUBCASE("sform with x flipped") {
    NiftiFile f = file(0.5f, 2, 3);
    f.sform(-0.5f, 2, 3, 1, 2, 3);
    std::vector<std::string> warnings;
    const Volume v = read(f, warnings);
    // -> x reversed: its origin moves to the far voxel, 1 - (3 - 1) x 0.5 = 0
    CHECK(v.dims() == Dims{3, 2, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(0, 2, 3));
    CHECK(v.value(0, 1, 1) == value(2, 1, 1));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(-0.5, 0, 0), Vec3d(0, 2, 0), Vec3d(0, 0, 3)}, Vec3d(1, 2, 3), value);
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find("byte 280 (srow_x, srow_y, srow_z): axes reordered to the world frame: index axis 0 runs "
                           "along -x (flipped)") != std::string::npos);
  }
  SUBCASE("sform with axes permuted, one flipped") {
    NiftiFile f = file(2, 3, 0.5f);
    // columns: index axis 0 along +y (2), 1 along -z (3), 2 along +x (0.5)
    f.sform_rows({{0, 0, 0.5f, 1}, {2, 0, 0, 2}, {0, -3, 0, 3}});
    std::vector<std::string> warnings;
    const Volume v = read(f, warnings);
    // -> dims 2 x 3 x 2, z origin 3 - (2 - 1) x 3 = 0
    CHECK(v.dims() == Dims{2, 3, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(1, 2, 0));
    CHECK(v.value(1, 2, 0) == value(2, 1, 1));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0, 2, 0), Vec3d(0, 0, -3), Vec3d(0.5, 0, 0)}, Vec3d(1, 2, 3), value);
    CHECK(warnings.size() == 1);
  }
  SUBCASE("qform with qfac -1: z flipped") {
    NiftiFile f = file(0.5f, 2, 3);
    f.put<std::int16_t>(252, 1).put<float>(76, -1.0f);                      // qform_code, qfac
    f.put<float>(268, 1.0f).put<float>(272, 2.0f).put<float>(276, 3.0f);  // qoffset
    std::vector<std::string> warnings;
    const Volume v = read(f, warnings);
    // -> z reversed: origin 3 - (2 - 1) x 3 = 0
    CHECK(v.dims() == Dims{3, 2, 2});
    CHECK(v.spacing() == Vec3d(0.5, 2, 3));
    CHECK(v.origin() == Vec3d(1, 2, 0));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0.5, 0, 0), Vec3d(0, 2, 0), Vec3d(0, 0, -3)}, Vec3d(1, 2, 3), value);
    CHECK(warnings.size() == 1);
  }
  SUBCASE("qform turning 90 degrees about z: x and y swapped, one flipped") {
    NiftiFile f = file(2, 0.5f, 3);
    // quaternion (cos 45, 0, 0, sin 45): R maps +x to +y and +y to -x
    f.put<std::int16_t>(252, 1).put<float>(76, 1.0f).put<float>(264, std::sqrt(0.5f));
    f.put<float>(268, 1.0f).put<float>(272, 2.0f).put<float>(276, 3.0f);
    std::vector<std::string> warnings;
    const Volume v = read(f, warnings);
    // -> index axis 0 (3 voxels, 2) along +y, 1 (2 voxels, 0.5) along -x: dims 2 x 3 x 2,
    //    x origin 1 - (2 - 1) x 0.5 = 0.5 (to float's precision of the quaternion)
    CHECK(v.dims() == Dims{2, 3, 2});
    CHECK(v.spacing().x == doctest::Approx(0.5));
    CHECK(v.spacing().y == doctest::Approx(2));
    CHECK(v.spacing().z == doctest::Approx(3));
    CHECK(v.origin().x == doctest::Approx(0.5));
    CHECK(v.origin().y == doctest::Approx(2));
    CHECK(v.origin().z == doctest::Approx(3));
    test::check_voxels_in_place(v, {3, 2, 2}, {Vec3d(0, 2, 0), Vec3d(-0.5, 0, 0), Vec3d(0, 0, 3)}, Vec3d(1, 2, 3), value);
    CHECK(warnings.size() == 1);
  }
}

TEST_CASE("a NIfTI file with neither sform nor qform has origin 0 and pixdim spacing") {
  test::TempDir dir;
  NiftiFile f = small();
  f.spacing(2, 3, 4);
  const Volume v = io::read_nifti(dir.write("n.nii", f.bytes()), nullptr);
  CHECK(v.type() == DataType::uint8);
  CHECK(v.spacing() == Vec3d(2, 3, 4));
  CHECK(v.origin() == Vec3d(0, 0, 0));
  CHECK(v.value(1, 1, 0) == 3);
}

TEST_CASE("NIfTI fixtures written by nibabel read exactly") {
  // tests/data/nifti/make_fixtures.sh: 4 x 3 x 2, stored = 100 i + 10 j + k - 50, affine
  // diag(0.5, 1.5, 2) offset (10, -20, 30); the int16 file scales by 2 and -1
  const std::string dir = std::string(VOLCAST_SOURCE_DIR) + "/tests/data/nifti/";
  struct Fixture {
    const char* name;
    double slope, inter;
  };
  for (const Fixture& fx : {Fixture{"nibabel_int16_scaled.nii", 2, -1}, Fixture{"nibabel_float32_be.nii.gz", 1, 0}}) {
    INFO(fx.name);
    std::vector<std::string> warnings;
    const Volume v = io::read_nifti(dir + fx.name, &warnings);
    CHECK(v.type() == DataType::float32);
    CHECK(v.dims() == Dims{4, 3, 2});
    CHECK(v.spacing() == Vec3d(0.5, 1.5, 2));
    CHECK(v.origin() == Vec3d(10, -20, 30));
    CHECK(warnings.size() == (fx.slope == 1 ? 0u : 1u));
    for (std::uint64_t k = 0; k < 2; ++k)
      for (std::uint64_t j = 0; j < 3; ++j)
        for (std::uint64_t i = 0; i < 4; ++i)
          CHECK(v.value(i, j, k) == fx.slope * (100.0 * double(i) + 10.0 * double(j) + double(k) - 50) + fx.inter);
  }
}

TEST_CASE("MRIcron's ch2bet template reads as 181 x 217 x 181 at 1 mm, where installed") {
  const std::string path = "/usr/share/mricron/templates/ch2bet.nii.gz";
  if (!test::file_exists(path)) {
    test::missing(path + " (Debian package mricron-data)");
    return;
  }
  const Volume v = io::read_nifti(path, nullptr);
  CHECK(v.type() == DataType::uint8);
  CHECK(v.dims() == Dims{181, 217, 181});
  CHECK(v.spacing() == Vec3d(1, 1, 1));
  // -> its sform is the identity with offset (-90, -125, -71)
  CHECK(v.origin() == Vec3d(-90, -125, -71));
}

TEST_CASE("a 4D NIfTI is a time series: each step reads its own voxels, .nii and .nii.gz alike") {
  test::TempDir dir;
  // 3 steps of 2x2x1 int16, step t voxel i = 100 t + i, scaled by 0.5 + 1 in the third file
  NiftiFile f;
  f.dims(2, 2, 1).type(4, 16).spacing(1, 2, 3);
  f.put<std::int16_t>(40, 4).put<std::int16_t>(48, 3);
  for (int t = 0; t < 3; ++t)
    for (int i = 0; i < 4; ++i) f.voxel<std::int16_t>(std::int16_t(100 * t + i));
  const std::string nii = dir.write("t.nii", f.bytes());
  const std::string gz = write_gz(dir.file("t.nii.gz"), f.bytes());
  NiftiFile scaled = f;
  scaled.put<float>(112, 0.5f).put<float>(116, 1.0f);
  const std::string sc = dir.write("s.nii", scaled.bytes());
  for (const std::string& path : {nii, gz, sc}) {
    INFO(path);
    CHECK(io::nifti_time_steps(path) == 3);
    for (int t = 0; t < 3; ++t) {
      const Volume v = io::read_nifti(path, nullptr, t);
      REQUIRE(v.dims() == Dims{2, 2, 1});
      CHECK(v.spacing() == Vec3d(1, 2, 3));
      for (int i = 0; i < 4; ++i) {
        const double stored = 100 * t + i;
        CHECK(v.value(std::uint64_t(i % 2), std::uint64_t(i / 2), 0) == (path == sc ? 0.5 * stored + 1 : stored));
      }
    }
    // Past the last step: the field and the count
    CHECK_THROWS_WITH_AS(io::read_nifti(path, nullptr, 3),
                         doctest::Contains("byte 48 (dim[4]): time step 3 is past the last, 2 (dim[4] = 3)"), InputError);
    // Without a step: step 0, with a warning saying so
    std::vector<std::string> warnings;
    const Volume first = io::read_nifti(path, &warnings);
    CHECK(first.value(1, 1, 0) == (path == sc ? 2.5 : 3));
    CHECK(std::count_if(warnings.begin(), warnings.end(), [](const std::string& w) {
            return w.find("holds 3 time steps (dim[4]); step 0 is read") != std::string::npos;
          }) == 1);
  }
  // A 3D file is one step
  CHECK(io::nifti_time_steps(dir.write("one.nii", small().bytes())) == 1);
  // A truncated series: the uncompressed size names the steps; gzip data ending before the
  // step asked for say so
  std::string cut = f.bytes();
  cut.resize(cut.size() - 8);
  CHECK_THROWS_WITH_AS(io::read_nifti(dir.write("cut.nii", cut), nullptr, 0),
                       doctest::Contains("holds 368 bytes, the header declares 376 (vox_offset 352 + 3 time steps of 8 bytes)"),
                       InputError);
  const std::string cut_gz = write_gz(dir.file("cut.nii.gz"), cut.substr(0, 352 + 8));
  CHECK(io::read_nifti(cut_gz, nullptr, 0).value(1, 1, 0) == 3);
  CHECK_THROWS_WITH_AS(io::read_nifti(cut_gz, nullptr, 2), doctest::Contains("the gzip data end before time step 2"),
                       InputError);
}

TEST_CASE("a .nii.gz's extensions are inflated and dropped, not held; a vox_offset past 256 MiB or past its data is refused") {
  test::TempDir dir;
  // 2 x 2 x 1 uint8 voxels after 64 MiB of extension bytes (zeros: about 64 KB of gzip data)
  const std::uint64_t offset = std::uint64_t(64) << 20;
  NiftiFile f = small();
  f.put<float>(108, float(offset));
  const std::string far = write_gz(dir.file("far.nii.gz"),
                                   f.bytes().substr(0, 352) + std::string(offset - 352, '\0') + f.bytes().substr(352));
  REQUIRE(test::file_exists(far));
  // -> read under a 16 MB budget (the reader asks for the 4 voxels' bytes, not vox_offset's 64 MiB)
  setenv("VOLCAST_MAX_MEMORY_BYTES", "16000000", 1);
  const std::string under_budget = error_of(far);
  unsetenv("VOLCAST_MAX_MEMORY_BYTES");
  CHECK(under_budget == "no error");
  // -> and the peak resident memory of a child that reads it grows by less than 32 MiB over
  // one that does not (buffering what is skipped would add the 64 MiB)
  auto peak_kb = [&](bool read) {
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      int code = 0;
      if (read) {
        try {
          code = io::read_nifti(far, nullptr).value(1, 1, 0) == 3 ? 0 : 3;
        } catch (...) {
          code = 4;
        }
      }
      ::_exit(code);
    }
    int status = 0;
    struct rusage ru {};
    REQUIRE(::wait4(child, &status, 0, &ru) == child);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    return long(ru.ru_maxrss);
  };
  const long idle = peak_kb(false), reading = peak_kb(true);
  INFO("peak RSS idle ", idle, " KB, reading ", reading, " KB");
  CHECK(reading - idle < 32 * 1024);

  // Refused from the header, before inflating: beyond the 256 MiB bound (a 4 GiB vox_offset),
  // and beyond what the gzip data can decode to (1032:1)
  NiftiFile huge = small();
  huge.put<float>(108, 4294967296.0f);
  std::string msg = error_of(write_gz(dir.file("huge.nii.gz"), huge.bytes()));
  INFO(msg);
  CHECK(msg.find("byte 108 (vox_offset): the voxels start at byte 4294967296, beyond the 268435456 (256 MiB)") !=
        std::string::npos);
  // One beyond any integer type (its conversion for the message was undefined: the fuzzer's find)
  huge.put<float>(108, 7.09755e22f);
  msg = error_of(write_gz(dir.file("huger.nii.gz"), huge.bytes()));
  CHECK(msg.find("byte 108 (vox_offset): the voxels start at byte 70975") != std::string::npos);
  NiftiFile claims = small();
  claims.put<float>(108, float(std::uint64_t(100) << 20));
  msg = error_of(write_gz(dir.file("claims.nii.gz"), claims.bytes()));
  CHECK(msg.find("byte 108 (vox_offset): the header declares 104857604 decoded bytes") != std::string::npos);
  CHECK(msg.find("bytes of gzip data can decode to (1032:1 at most)") != std::string::npos);
  // Within both bounds but past the data present: 100 KB of incompressible bytes, vox_offset 200 KB
  NiftiFile past = small();
  past.put<float>(108, 200000.0f);
  std::string noise = past.bytes().substr(0, 352);
  std::uint32_t x = 12345;
  for (int i = 0; i < 100000; ++i) noise.push_back(char((x = x * 1664525u + 1013904223u) >> 24));
  msg = error_of(write_gz(dir.file("past.nii.gz"), noise));
  CHECK(msg.find("byte 108 (vox_offset): the voxels start at byte 200000, past the end of the decompressed data") !=
        std::string::npos);
}

TEST_CASE("bad NIfTI files are errors naming the file and the field's byte offset") {
  test::TempDir dir;
  struct Case {
    std::string content;
    std::vector<const char*> parts;
  };
  auto with = [](auto&& edit) {
    NiftiFile f = small();
    edit(f);
    return f.bytes();
  };
  const std::vector<Case> cases = {
      {"short", {"holds 5 bytes", "348"}},
      {with([](NiftiFile& f) { f.put<std::int32_t>(0, 349); }), {"byte 0 (sizeof_hdr)", "not a NIfTI-1 file"}},
      {with([](NiftiFile& f) { f.put<std::int32_t>(0, 540); }), {"byte 0 (sizeof_hdr)", "NIfTI-2"}},
      {with([](NiftiFile& f) { std::memcpy(&f.bytes()[344], "ni1\0", 4); }), {"byte 344 (magic)", ".hdr/.img pair"}},
      {with([](NiftiFile& f) { std::memcpy(&f.bytes()[344], "abc\0", 4); }), {"byte 344 (magic)", "not a NIfTI-1 single file"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(40, 2); }), {"byte 40 (dim[0])", "expected 3"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(40, 4).put<std::int16_t>(48, 2); }),
       {"holds 356 bytes", "declares 360", "2 time steps of 4 bytes"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(40, 4).put<std::int16_t>(48, 0); }), {"byte 48 (dim[4])", "time steps must be >= 1"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(40, 5).put<std::int16_t>(48, 1).put<std::int16_t>(50, 2); }),
       {"byte 50 (dim[5])", "only volumes over time", "got 2"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(40, 8); }), {"byte 40 (dim[0])", "or 4 for a time series, got 8"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(44, 0); }), {"byte 44 (dim[2])", ">= 1"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(46, -3); }), {"byte 46 (dim[3])", ">= 1, got -3"}},
      {with([](NiftiFile& f) { f.type(128, 24); }), {"byte 70 (datatype)", "unsupported datatype 128", "512 (uint16)"}},
      {with([](NiftiFile& f) { f.type(2, 16); }), {"byte 72 (bitpix)", "16 bits contradict datatype 2"}},
      {with([](NiftiFile& f) { f.put<float>(84, 0.0f); }), {"byte 84 (pixdim[2])", "> 0"}},
      {with([](NiftiFile& f) { f.put<float>(88, std::nanf("")); }), {"byte 88 (pixdim[3])", "finite"}},
      {with([](NiftiFile& f) { f.put<float>(108, 300); }), {"byte 108 (vox_offset)", ">= 352"}},
      {with([](NiftiFile& f) { f.put<float>(108, 352.5f); }), {"byte 108 (vox_offset)", "whole number"}},
      {with([](NiftiFile& f) { f.put<float>(108, 4000); }), {"byte 108 (vox_offset)", "past the end"}},
      {with([](NiftiFile& f) { f.bytes().pop_back(); }), {"voxels from byte 352", "hold 3 bytes", "declares 4"}},
      {with([](NiftiFile& f) { f.voxel<std::uint8_t>(9); }), {"voxels from byte 352", "hold 5 bytes"}},
      {with([](NiftiFile& f) { f.sform(1, 1, 1, 0, 0, 0).put<float>(296, 0.5f); }),
       {"byte 280 (srow_x, srow_y, srow_z)", "index axis 0 direction (1, 0.5, 0) is rotated or sheared",
        "until volumes carry a transform"}},
      {with([](NiftiFile& f) { f.sform(1, 1, 1, 0, 0, 0).put<float>(300, std::nanf("")); }), {"byte 300 (srow_y)", "non-finite"}},
      {with([](NiftiFile& f) { f.put<std::int16_t>(252, 1).put<float>(260, 0.7f); }),
       {"byte 256 (quatern_b/c/d, pixdim[0] = qfac)", "is rotated or sheared", "until volumes carry a transform"}},
  };
  for (const Case& c : cases) {
    const std::string path = dir.write("bad.nii", c.content);
    const std::string msg = error_of(path);
    INFO("message: ", msg);
    CHECK(msg.find("'" + path + "'") != std::string::npos);
    for (const char* p : c.parts) CHECK(msg.find(p) != std::string::npos);
  }

  // Gzip: not gzip, corrupt, truncated
  const std::string good = small().bytes();
  const std::string gz_path = write_gz(dir.file("ok.nii.gz"), good);
  CHECK(error_of(gz_path) == "no error");
  const std::string gz = test::read_file(gz_path);
  std::string corrupt = gz;
  for (std::size_t i = 10; i < corrupt.size() - 8; ++i) corrupt[i] = char(0xff);
  const struct {
    std::string content;
    const char* part;
  } gz_cases[] = {{good, "not gzip-compressed"},
                  {corrupt, "corrupt gzip data"},
                  {gz.substr(0, gz.size() / 2), "truncated"},
                  {gz + "trailing junk", "not gzip data follow"}};
  for (const auto& c : gz_cases) {
    const std::string path = dir.write("bad.nii.gz", c.content);
    const std::string msg = error_of(path);
    INFO("message: ", msg);
    CHECK(msg.find("'" + path + "'") != std::string::npos);
    CHECK(msg.find(c.part) != std::string::npos);
  }
}

}  // TEST_SUITE
