// What the volume file readers share (engine/src/io/nrrd.cpp, metaimage.cpp, nifti.cpp):
// reading a whole file, gzip/zlib decompression, and turning a block of voxels of any
// source type into a Volume of a type the renderers keep. Every error is an InputError
// that names the file (and, where it applies, the header field or byte offset).
#pragma once

#include <zlib.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "volcast/volume.h"

namespace volcast::io {

// What a scene's volume section picks in an OME-Zarr store (volume.level, volume.channel):
// the level (0: full resolution) and the channel, each 0 by default; other formats have
// only level 0 and channel 0
struct ZarrPick {
  int level = 0;
  int channel = 0;
};

// The voxel types files hold
enum class SourceType { uint8, int8, uint16, int16, uint32, int32, uint64, int64, float32, float64 };
std::size_t source_bytes(SourceType t);
std::string_view to_string(SourceType t);
// The type the renderers keep a source type as: uint8, uint16 and int16 as they are, int8 as
// int16, the others as float32 (make_volume)
DataType kept_type(SourceType t);

// Checks that `path` names a regular file before it is opened for reading (symlinks
// followed): a FIFO, socket, device or directory would block, never end or read as
// something else. Throws InputError "`what` 'path' is a FIFO ...". Returns the file's
// size, and records the file in every InputRecorder alive on this thread.
std::uint64_t check_input_file(const std::string& path, const std::string& what);

// Lists the files read on this thread while it is alive (Scene::inputs: the files an
// output must not overwrite).
class InputRecorder {
 public:
  InputRecorder();
  ~InputRecorder();
  InputRecorder(const InputRecorder&) = delete;
  InputRecorder& operator=(const InputRecorder&) = delete;
  std::vector<std::string> files;
};

// The whole file. Throws for a missing or unreadable path, a directory or other non-regular
// file (symlinks are followed; a loop fails to open), and a file larger than `limit` bytes.
std::vector<std::uint8_t> read_file_bytes(const std::string& path, std::uint64_t limit = ~std::uint64_t(0));

// gzip or zlib data (detected from the header; gzip members may be concatenated) inflated
// on demand, so a reader can inflate a header first and then exactly the bytes it
// declares: a small file that would inflate to gigabytes costs only what is asked. Errors
// name `what` and call the data `kind` ("gzip", "compressed"): corrupt data (zlib's
// message and the compressed offset), a stream truncated inside, and, when
// `trailing_is_error`, bytes after the last stream.
class Inflater {
 public:
  Inflater(const std::uint8_t* data, std::size_t size, std::string what, std::string kind, bool trailing_is_error);
  ~Inflater();
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
  // Appends decompressed bytes to `out` until it holds `total` bytes or the data end
  void read_to(std::vector<std::uint8_t>& out, std::uint64_t total);
  // Whether decompressed data remain
  bool more();
  // Inflates and drops up to `count` bytes (in pieces of at most 1 MiB, so what is skipped is
  // never held); returns how many there were before the data end
  std::uint64_t skip(std::uint64_t count);

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::string what_, kind_;
  bool trailing_is_error_;
  z_stream z_{};
  std::size_t in_pos_ = 0;
  std::uint64_t decoded_ = 0;
  bool done_ = false;
};

// Inflates gzip or zlib data (detected from the header) that must decode to exactly
// `expected` bytes, through Inflater. Throws, naming `what`, for corrupt data, truncated
// data, or a different decoded size (both numbers).
std::vector<std::uint8_t> inflate(const std::uint8_t* data, std::size_t size, std::uint64_t expected,
                                  const std::string& what);

// The voxels of `grid` as `type` in `endian` byte order at data[0 .. bytes), which must be
// exactly dims x source_bytes(type) long (a shorter or longer block is an error naming both
// sizes). Types the renderers keep (uint8, uint16, int16, float32) are kept; int8 becomes
// int16, the others float32, each with a warning stating the conversion and the value
// range (and that integers beyond 2^24 lose precision). Non-finite float voxels are
// replaced as the raw reader does (docs/model.md section 1), with a warning.
Volume make_volume(SourceType type, Endian endian, const std::uint8_t* data, std::uint64_t bytes, const Grid& grid,
                   const std::string& what, std::vector<std::string>* warnings);

// What a reader's header declares, the middle of the pipeline every reader follows
// (header -> layout -> payload -> finish_volume): the voxels' type and byte order, the
// grid in index order, the world step of each index axis (orient() reads them) and where
// the orientation came from (for messages).
struct VolumeLayout {
  SourceType type = SourceType::uint8;
  Endian endian = Endian::little;
  int dimension = 3;  // 2 for a single slice
  Grid grid;
  std::array<Vec3d, 3> axes{Vec3d(1, 0, 0), Vec3d(0, 1, 0), Vec3d(0, 0, 1)};
  std::string orientation_what;
  std::uint64_t time_steps = 1;  // a NIfTI's dim[4]: volumes over time, one after another
  std::uint64_t source_bytes() const;  // dims x the type's size (check_layout_fits first)
};

// Refuses, naming `where`, sizes that overflow 64 bits or need more memory than the budget
// holds, as the file's type and as the type the renderers keep, before anything is read
void check_layout_fits(const VolumeLayout& layout, const std::string& where);

// The end of every reader: the payload (exactly dims x the type's size) converted to a type
// the renderers keep (make_volume) and oriented into the world frame (orient)
Volume finish_volume(const VolumeLayout& layout, const std::uint8_t* data, std::uint64_t bytes, const std::string& what,
                     std::vector<std::string>* warnings);

// The volume `v` (voxels in the file's index order, x fastest) in the world frame, where
// directions[a] is the world vector of one step along index axis a (its length is the
// spacing) and `origin` the world position of voxel (0, 0, 0). Directions that are a signed
// permutation of the world axes (each within 1e-4 of its length of one axis, as for DICOM's
// cosines) are exact in the axis-aligned grid: an axis running backwards is reversed (the
// origin on its world axis moves to its far end, origin - (n - 1) * spacing), and the axes
// are transposed so that array axis k runs along world axis k; every voxel keeps its world
// position, and a warning says what was done. Identity directions return `v` itself (no
// copy) when its grid already holds that spacing and origin, as the readers build it.
// Rotated, sheared, degenerate or zero-length directions throw InputError naming `what`.
Volume orient(Volume v, const std::array<Vec3d, 3>& directions, const Vec3d& origin, const std::string& what,
              std::vector<std::string>* warnings);

// Where each index axis of a file runs in the world frame, by orient()'s rules (and with its
// errors): index axis a along world axis world[a], backwards where flipped[a]; `grid` is the
// oriented grid of a volume of `dims` voxels in index order
struct Orientation {
  std::array<int, 3> world{};
  std::array<bool, 3> flipped{};
  Grid grid;
};
Orientation orientation(const Dims& dims, const std::array<Vec3d, 3>& directions, const Vec3d& origin,
                        const std::string& what);

// Where a file's voxels lie, so that one box of them can be read without the rest (a brick of
// a data-parallel frame, docs/scaling.md): the layout as the whole read sees it (orientation
// read), the file holding the voxels, and how they are stored there
struct VoxelSource {
  VolumeLayout layout;
  std::string path;             // the file that holds the voxels (a detached NRRD's data file)
  std::string what;             // names it in messages
  bool gzip = false;            // a gzip or zlib stream, else the voxels as they are
  std::uint64_t offset = 0;     // raw: the first voxel's byte; gzip: the stream's first byte
  std::uint64_t file_size = 0;  // raw: the size the whole read requires of the file
  std::uint64_t skip = 0;       // gzip: decoded bytes before the voxels
  bool last = true;             // gzip: the voxels end the stream (the whole read checks that)
  // NIfTI's scl_slope and scl_inter, applied to the converted box (in index order) as the
  // whole read applies them to the whole volume; empty for none
  std::function<Volume(const Volume&)> transform;
  DataType kept = DataType::uint8;  // the type the box is kept as
};

// The voxels of `path` as a VoxelSource where a box can be read alone: NRRD (raw or gzip, in
// the file or a data file, no line skip) and NIfTI-1 (.nii or .nii.gz, time step `time`, -1
// for 0). Else std::nullopt, with the reason in `why_not` (the whole read then applies, with
// its errors). Header errors throw as the whole read's do.
std::optional<VoxelSource> voxel_source(const std::string& path, int time, std::string* why_not);
std::optional<VoxelSource> nrrd_source(const std::string& path, std::string* why_not);
std::optional<VoxelSource> nifti_source(const std::string& path, int time, std::string* why_not);

// The box of a file's index grid (`file_dims` voxels) that orientation `o` maps the world box
// [first, first + dims) of the oriented grid to
struct FileBox {
  Dims first{}, dims{};
};
FileBox file_box(const Orientation& o, const Dims& file_dims, const Dims& first, const Dims& dims);
// A box's voxels read in the file's index order (`v`, its grid on the file's spacing),
// oriented as the whole volume is, with its origin exactly where the whole oriented grid
// `whole` puts voxel `first`
Volume orient_box(Volume v, const std::array<Vec3d, 3>& axes, const Vec3d& file_origin, const FileBox& box,
                  const Grid& whole, const Dims& first, const std::string& what);

// A volume file one box of which can be read without the rest: its oriented grid, the type
// every box is kept as, the files it reads, and the read of a box [first, first + dims) of
// that grid (on its spacing, the box's first voxel as origin)
struct BoxSource {
  Grid grid;
  DataType kept = DataType::uint8;
  std::vector<std::string> files;
  std::function<Volume(const Dims& first, const Dims& dims, std::vector<std::string>* warnings)> read;
};
// NRRD and NIfTI through voxel_source and read_source_box; a DICOM series through
// dicom_box_source; an OME-Zarr store reading only the chunks a box overlaps (io/zarr.h).
// Else std::nullopt with the reason in `why_not`.
std::optional<BoxSource> box_source(const std::string& path, int time, std::string* why_not, const ZarrPick& pick = {});
// A DICOM series (a directory, or a file standing for its series, as read_dicom_series reads
// it): every slice's header read, each box decoding only the slices it crosses. Boxes are
// kept in the smallest type that holds every value the headers allow (BitsStored,
// PixelRepresentation, RescaleSlope and RescaleIntercept of every slice), which may be wider
// than the type the whole read picks from the values themselves; the values are the same.
std::optional<BoxSource> dicom_box_source(const std::string& path, std::string* why_not);

// The box [first, first + dims) of the oriented volume (voxel coordinates of
// orientation(...).grid), on its spacing with the box's first voxel as origin. Raw voxels are
// read row by row from their byte offsets; a gzip stream is decoded one slice at a time to
// its end (no random access, and its length is checked as the whole read checks it), keeping
// the box's rows. The voxels are converted as the whole read converts them; a non-finite
// float is an InputError naming its byte offset (the whole volume's range would replace it).
Volume read_source_box(const VoxelSource& source, const Dims& first, const Dims& dims,
                       std::vector<std::string>* warnings);

// Parses a finite decimal number / a non-negative integer from text, or throws naming `what`.
double parse_number(const std::string& text, const std::string& what);
std::uint64_t parse_count(const std::string& text, const std::string& what);

// The volume in `path`, by its extension: .nrrd/.nhdr (NRRD), .mha/.mhd (MetaImage),
// .nii/.nii.gz (NIfTI-1), an OME-Zarr store (io/zarr.h: a directory ending in .zarr or
// holding .zattrs, .zgroup or zarr.json); else DICOM for a .dcm file, a directory, or a file with the DICOM
// preamble ("DICM" at byte 128). `format_of` returns "" for anything else.
std::string format_of(const std::string& path);
// `time`: the time step of a file that holds volumes over time (a 4D NIfTI); -1 reads step 0
// (with a warning when there are more), and a file of one volume has only step 0.
Volume read_volume_file(const std::string& path, std::vector<std::string>* warnings, int time = -1,
                        const ZarrPick& pick = {});
// The number of time steps in `path`: a NIfTI's dim[4], an OME-Zarr's time axis, 1 for every
// other format
std::uint64_t volume_time_steps(const std::string& path);

// The readers (each in its own file)
Volume read_nrrd(const std::string& path, std::vector<std::string>* warnings);
Volume read_metaimage(const std::string& path, std::vector<std::string>* warnings);
// A NIfTI's time step `time` (dim[4] volumes one after another; -1: step 0, with a warning
// when there are more); a .nii reads only that step's bytes, a .nii.gz decodes the steps
// before it too (a compressed stream has no random access)
Volume read_nifti(const std::string& path, std::vector<std::string>* warnings, int time = -1);
// The number of time steps (dim[4]) a NIfTI holds, from its header; 1 for a 3D volume
std::uint64_t nifti_time_steps(const std::string& path);

// The DICOM series in the directory `path`, or, for a file, the series of that file in its
// directory (README.md, "volume files"). Files that are not DICOM images are skipped.
Volume read_dicom_series(const std::string& path, std::vector<std::string>* warnings);
// Whether `path` starts with the 128-byte preamble and "DICM" of a DICOM Part 10 file.
bool is_dicom_file(const std::string& path);

}  // namespace volcast::io

namespace volcast::io {

// Writes `v` as `path` by its extension: .raw (the voxels, with a JSON sidecar `path`.json
// that is a volcast scene reading them: {"volume": {"file", "dims", "dtype", "spacing",
// "origin"}}), .nrrd (attached raw, little endian) or .mha (inline raw). Written
// atomically (nothing partial, an existing file undamaged; the .raw and its sidecar as one
// transaction); throws InputError for another
// extension. .nii/.nii.gz: NIfTI-1 with the grid in the sform (InputError beyond 32767
// voxels per axis). .zarr / .ome.zarr: an OME-Zarr v0.4 store with its pyramid (io/zarr.h,
// write_zarr: a directory, written beside the target and renamed onto it). Returns the
// paths written.
// Outputs follow io/output_files.h; none may be one of `inputs`.
std::vector<std::string> write_volume_file(const Volume& v, const std::string& path,
                                           const std::vector<std::string>& inputs = {});

}  // namespace volcast::io
