// A scene file's "volume" section (README, "volume"): a generator, a raw file with its
// dims and type, or a volume file (NRRD, MetaImage, NIfTI, DICOM) by name, or a time series
// of them (volume.files, a 4D NIfTI; volume.time picks the step read); relative paths
// from `base_dir`. Sizes and memory are checked before anything is allocated.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/volume_io.h"
#include "json_read.h"
#include "volcast/scene.h"
#include "volcast/volume.h"

namespace volcast {

struct ParsedVolume {
  std::shared_ptr<const Volume> volume;
  std::string source;  // the generator's name or the file's path
  bool paper = false;  // the paper phantom (its own transfer function by default)
  std::shared_ptr<const TimeSeries> series;  // volume.files or a 4D NIfTI; null: one volume
  int time = 0;                              // the step `volume` is (volume.time)
  std::vector<std::string> step_files;       // every step's file (outputs must not overwrite them)
};

ParsedVolume parse_volume(const nlohmann::json& v, const json_read::Where& at, const std::string& base_dir,
                          std::vector<std::string>* warnings);

// A "volume" section that is one raw file (file with dims and dtype; no series, no time
// step) as its spec, checked as parse_volume checks it, without reading the voxels; nullopt
// for any other section
std::optional<RawFileSpec> raw_volume_spec(const nlohmann::json& v, const json_read::Where& at, const std::string& base_dir);

// A "volume" section that is one volume file by name (NRRD, MetaImage, NIfTI, DICOM; only
// "file" and an integer "time"): its resolved path and time step (-1 when not given);
// nullopt for any other section (parse_volume then checks it)
struct VolumeFileSpec {
  std::string path;
  int time = -1;
  io::ZarrPick pick;  // an OME-Zarr store's level and channel
};
std::optional<VolumeFileSpec> volume_file_spec(const nlohmann::json& v, const std::string& base_dir);

}  // namespace volcast
