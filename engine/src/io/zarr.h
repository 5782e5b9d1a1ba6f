// OME-Zarr images (the NGFF standard: v0.4 on Zarr v2 arrays, v0.5 on Zarr v3): their
// metadata (zarr_meta.cpp), chunk codecs (zarr_codecs.cpp), reads of a box of chunks
// (zarr.cpp) and the writer with its pyramid (zarr_write.cpp). README.md "volume files" says
// what is read and refused. Every error is an InputError naming the file and, for metadata,
// the key path in it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "volcast/volume.h"

namespace volcast::io {

// A chunk's codec: v2's compressor, or one of v3's bytes-to-bytes codecs
enum class ZarrCodec { zlib, gzip, zstd, blosc };

// One level's array: its shape and chunks in the array's axis order (the last axis fastest)
struct ZarrArray {
  std::string dir;   // the array's directory
  std::string meta;  // its metadata file (.zarray or zarr.json), for messages
  int zarr_format = 2;
  std::vector<std::uint64_t> shape, chunks;
  SourceType type = SourceType::uint8;
  Endian endian = Endian::little;
  std::string dtype;                    // as the metadata writes it
  std::vector<ZarrCodec> codecs;        // applied in this order when encoding (decoded in reverse)
  char separator = '.';                 // between chunk indices in a key
  std::string key_prefix;               // v3 "default" keys: "c" and the separator
  std::vector<std::uint8_t> fill;       // one voxel of the fill value, in the array's byte order
  // The key (a path under dir) of the chunk at grid index `index`
  std::string chunk_key(const std::vector<std::uint64_t>& index) const;
};

// The image: its axes, the level chosen, and where that level's voxels sit in volcast's grid
// (x = the last axis, y the one before, z the one before that; spacing and origin in the
// axes' unit, from the level's scale and translation and the multiscale's own)
struct ZarrImage {
  std::string path;                  // the store (the group's directory)
  std::vector<std::string> axis_names;
  int time_axis = -1, channel_axis = -1;
  std::vector<int> space_axes;       // 2 or 3, in array order (z, y, x)
  std::vector<std::string> level_paths;
  int level = 0;
  ZarrArray array;                   // the chosen level's
  Grid grid;                         // dims (x, y, z), spacing, origin of the chosen level
  std::string unit;                  // the space axes' unit ("" when none is given)
  std::uint64_t time_steps = 1, channels = 1;
  std::string what() const;          // "OME-Zarr 'path' level N", for messages
};

// Whether `path` is a Zarr store: a directory whose name ends in .zarr (case-insensitive, so
// .ome.zarr too), or one holding .zattrs, .zgroup or zarr.json
bool is_zarr_path(const std::string& path);

// The image at `path`, level `level` (0: full resolution), its metadata read and checked
// (InputError for bad JSON, missing or malformed keys, an unsupported dtype, codec, filter
// or chunk layout, a level out of range); `warnings` gets the notes (units, axes)
ZarrImage open_zarr(const std::string& path, int level, std::vector<std::string>* warnings);

// The box [first, first + dims) of the grid (x, y, z) at time step `time` and channel
// `channel` (each 0 where the image has no such axis), reading only the chunks the box
// overlaps (a missing chunk file holds the fill value). `whole`: the box is the whole grid,
// and non-finite floats are replaced as every reader does; a box alone refuses them (the
// whole volume's range would replace them), as volume_box.cpp's reads do.
Volume read_zarr_box(const ZarrImage& image, std::uint64_t time, std::uint64_t channel, const Dims& first,
                     const Dims& dims, bool whole, std::vector<std::string>* warnings);

Volume read_zarr(const std::string& path, const ZarrPick& pick, int time, std::vector<std::string>* warnings);
std::uint64_t zarr_time_steps(const std::string& path);
std::optional<BoxSource> zarr_box_source(const std::string& path, const ZarrPick& pick, int time);

// Codecs (zarr_codecs.cpp). A chunk's stored bytes decoded through `codecs` (in reverse) to
// exactly `expected` bytes; errors name `what` (the chunk file) and the codec.
std::vector<std::uint8_t> decode_chunk(std::vector<std::uint8_t> bytes, const std::vector<ZarrCodec>& codecs,
                                       std::uint64_t expected, const std::string& what);
// zlib (RFC 1950) compression of a chunk, as numcodecs' "zlib" writes it
std::vector<std::uint8_t> zlib_compress(const std::vector<std::uint8_t>& data, int level, const std::string& what);
const char* codec_name(ZarrCodec c);

// Writing (zarr_write.cpp): `v` as an OME-Zarr v0.4 store (Zarr v2) at `path` with its
// pyramid, chunks of `chunk` voxels an axis, zlib-compressed unless `raw`. Written into a
// temporary directory beside `path` and renamed onto it; an existing store at `path` is
// replaced whole only after the new one is complete, anything else there is refused, as is
// a store that is or holds one of `inputs`. Returns the paths written (the store).
struct ZarrWriteOptions {
  std::uint64_t chunk = 64;
  bool raw = false;
};
std::vector<std::string> write_zarr(const Volume& v, const std::string& path, const std::vector<std::string>& inputs,
                                    const ZarrWriteOptions& options = {});
// The checks write_zarr makes before writing (volcast convert makes them before the read)
void check_zarr_output(const std::string& path, const std::vector<std::string>& inputs);
// The pyramid's next level: half the grid along each axis (rounded down: an odd last voxel
// is dropped), each voxel the mean of the 2 x 2 x 2 it covers (integer types
// rounded to nearest), its spacing doubled and its origin at the centre of those voxels
Volume downsample_half(const Volume& v);

}  // namespace volcast::io
