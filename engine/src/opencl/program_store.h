// Program binaries kept on disk between processes: a fresh process's first frame loads its
// kernel's binary (milliseconds) instead of handing the source to the OpenCL compiler again
// (PoCL preprocesses and hashes the whole source every time, about 55 ms on 2 AVX-512 cores
// even when its own cache holds the result; docs/performance.md).
//
// Where: $VOLCAST_CACHE_DIR/programs, else $XDG_CACHE_HOME/volcast/programs, else
// $HOME/.cache/volcast/programs; VOLCAST_CACHE_DIR=off keeps nothing. A file is named by a
// hash of everything the binary depends on (the platform, the device, its driver and OpenCL
// C versions, the build options and the whole source) and holds that hash again, so a file
// that is another key's, truncated or damaged is passed over (and replaced by the next
// build). Files are written to a temporary and renamed, so processes racing on one key see
// either nothing or a whole file. The store is a cache: a directory that cannot be made or
// written costs the next process a build, never an error. It holds at most kStoreFiles
// programs (a few hundred KiB each on PoCL): storing one more removes the least recently used.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace volcast::ocl {

constexpr std::size_t kStoreFiles = 256;

struct ProgramKey {
  std::string name;  // the file name: 32 hex digits
  std::string hash;  // the 128-bit hash the file must hold, as 16 bytes
};

// The key of a program built from `source` with `options` on the device `identity` (its
// platform, name, driver and OpenCL C versions)
ProgramKey program_key(const std::string& identity, const std::string& options, const std::string& source);

// The store's directory, or "" when VOLCAST_CACHE_DIR is "off" or no directory is known
std::string program_store_dir();

// The binary kept for `key` in `dir`, or nothing (no file, another key's, short or damaged)
std::optional<std::vector<unsigned char>> load_program_binary(const std::string& dir, const ProgramKey& key);

// Keeps `binary` for `key` in `dir` (made if missing); false where it could not (nothing
// is left behind)
bool store_program_binary(const std::string& dir, const ProgramKey& key, const std::vector<unsigned char>& binary);

}  // namespace volcast::ocl
