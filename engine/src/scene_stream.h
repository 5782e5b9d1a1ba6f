// A scene's volume file larger than the memory budget, kept as its file (docs/model.md section
// 15.1): whether a "volume" section streams, the one pass over the file that finds its value
// ranges, and the stand-in the scene holds in place of the voxels.
#pragma once

#include <memory>
#include <string>

#include "json_read.h"
#include "volcast/scene.h"

namespace volcast {

// The streamed volume of a "volume" section that is one raw file (dims and dtype given), or one
// NRRD or NIfTI file whose voxels are not compressed, or one OME-Zarr store, where its voxels
// take more than the memory budget (memory_budget.h): their value range and every block's, made
// in one pass over the file a slab of whole blocks at a time. Null where the section is
// anything else or its voxels fit (parse_volume then reads them whole, or refuses them).
std::shared_ptr<const StreamedVolume> stream_volume_file(const nlohmann::json& v, const json_read::Where& at,
                                                         const std::string& base_dir);

// Where the section is a file that would stream (one beyond the memory budget that the box
// reader reads) on a path that reads its volume whole (`what`: "several volumes"), the reason
// naming the file, its bytes, the budget and what to do; else "" (no voxel is read)
std::string refuse_streaming(const nlohmann::json& v, const json_read::Where& at, const std::string& base_dir,
                             const std::string& what);

// The 2 x 2 x 2 voxels standing in for a streamed volume: its type, its box (origin and the
// whole extent as spacing) and its value range (the first voxel the least value, the last the
// greatest, the others the least)
std::shared_ptr<const Volume> streamed_stand_in(const StreamedVolume& s);

// A streamed scene's sections (model 15.1): the camera and the transfer function given (their
// defaults read every voxel: the visible content, the histogram), no label volume. InputError
// naming the key, the file and the budget.
void check_streamed_scene(const nlohmann::json& root, const json_read::Where& top, const StreamedVolume& s);

}  // namespace volcast
