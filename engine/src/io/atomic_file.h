// Atomic file replacement: write to a temporary file in the target's directory, then
// rename it over the target, so a failed write leaves no partial file and never damages
// an existing one.
#pragma once

#include <functional>
#include <string>

namespace volcast::io {

// Calls write(temp_path) and renames temp_path over `path`. If write throws or the rename
// fails, the temporary file is removed and the error propagates (as RuntimeError naming
// `path` for the rename). The temporary is created with mkstemp next to `path`.
void write_atomically(const std::string& path, const std::function<void(const std::string& temp_path)>& write);

}  // namespace volcast::io
