// Temporary output files (io/output_files.h) and their removal when SIGINT or SIGTERM ends
// the process: every temporary is registered before it exists, and the handler removes
// every registered one, then lets the signal end the process (or the handler it chains to).
//
// The handler is installed while temporaries exist, over the default action or over a
// handler an OpenCL runtime installed (RuntimeSignalScope); a handler the host installed
// itself (Python's SIGINT) is kept, and the host's unwinding removes the temporaries.
#pragma once

#include <signal.h>

#include <cstddef>
#include <string>

namespace volcast::io {

// Creates the empty file `dir`/.`base`.tmp.XXXXXX (mode 0600) and returns its path; it is
// registered for removal on SIGINT/SIGTERM before it is created. Throws RuntimeError
// "cannot write 'target': cannot create a temporary file in 'dir': <reason>".
std::string create_temporary(const std::string& dir, const std::string& base, const std::string& target);
// The same for a directory (an OME-Zarr store being written): `dir`/.`base`.tmp.XXXXXX,
// removed with everything in it on SIGINT/SIGTERM or by remove_temporary
std::string create_temporary_directory(const std::string& dir, const std::string& base, const std::string& target);
// Removes the temporary (a directory with its contents) and its registration (nothing for
// an empty path)
void remove_temporary(const std::string& path);
// Drops the registration only: the temporary was renamed onto its target
void forget_temporary(const std::string& path);
// The temporaries registered now
std::size_t registered_temporaries();

// Wraps an OpenCL runtime's initialisation (device discovery, contexts, program builds).
// PoCL's LLVM installs its own SIGINT and SIGTERM handlers there (they remove LLVM's files
// and re-raise), over volcast's or over the default action. A handler that appears within the
// scope, where the default action or volcast's was before, is taken as the runtime's:
// volcast's handler goes back on top of it (now, if temporaries exist, else when one is
// created) and chains to it, restoring it and re-raising after removing the temporaries.
class RuntimeSignalScope {
 public:
  RuntimeSignalScope();
  ~RuntimeSignalScope();
  RuntimeSignalScope(const RuntimeSignalScope&) = delete;
  RuntimeSignalScope& operator=(const RuntimeSignalScope&) = delete;

 private:
  struct sigaction before_[2];
};

}  // namespace volcast::io
