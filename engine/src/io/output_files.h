// The output rules (docs/input-errors.md, "Outputs"): every file volcast writes goes
// through OutputFiles, which checks all targets before any work is done and then writes
// them as one transaction.
//
//   - an existing regular file is replaced atomically (a temporary in its directory, then
//     rename(2)), keeping its mode and, where permitted, its owner;
//   - a symlink is followed (to any depth) and its final target replaced; the link stays;
//     in a sticky world-writable directory only a link of the caller's or of the directory's
//     owner is followed (the kernel's fs.protected_symlinks rule), others are refused;
//   - a character device (/dev/null, /dev/full, a terminal) is written in place; a write
//     error there is a RuntimeError;
//   - directories, FIFOs, sockets and block devices are refused (InputError) before
//     anything is written;
//   - an output that is the same file (device and inode, or the same resolved name when it
//     does not exist yet) as an input or as another output is refused;
//   - every output's temporary is made when the outputs are checked (so a directory that
//     refuses files fails before any work), written, and nothing is renamed until all writes
//     succeeded; SIGINT and SIGTERM while temporaries exist remove them and re-raise
//     (io/temporaries.h, which also says how this survives an OpenCL runtime's handlers).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace volcast::io {

struct OutputSpec {
  std::string path;
  std::string what;  // how the user named it in messages ("-o", "--png", "output")
};

class OutputFiles {
 public:
  // Checks every output (InputError naming `what` and the path) and makes its temporary
  // (InputError when its directory refuses one); `inputs` are the files the outputs must
  // not overwrite.
  OutputFiles(std::vector<OutputSpec> outputs, const std::vector<std::string>& inputs = {});
  ~OutputFiles();
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;

  // Calls write(temporary path) for output `index`; the temporary is removed when write
  // throws (the error propagates).
  void write(std::size_t index, const std::function<void(const std::string& temp_path)>& write);
  // Moves every written temporary to its target: character devices first (the step that
  // can fail on a full device), then the renames. Throws RuntimeError naming the target.
  void commit();

 private:
  struct Target {
    OutputSpec spec;
    std::string resolved;
    bool exists = false, device = false;
    unsigned mode = 0, uid = 0, gid = 0;
    std::string temp;      // made by the constructor (io/temporaries.h)
    bool written = false;  // write() filled temp
  };
  static std::string temporary_dir(const Target& t);
  std::vector<Target> targets_;
};

// One output: check, write through a temporary, commit.
void write_output(const std::string& path, const std::string& what,
                  const std::function<void(const std::string& temp_path)>& write,
                  const std::vector<std::string>& inputs = {});

}  // namespace volcast::io
