// The public face of the volume readers and writers (volcast/volume_file.h).
#include "volcast/volume_file.h"

#include "io/volume_io.h"

namespace volcast {

Volume read_volume(const std::string& path, std::vector<std::string>* warnings) {
  return io::read_volume_file(path, warnings);
}

std::vector<std::string> write_volume(const Volume& volume, const std::string& path) {
  return io::write_volume_file(volume, path);
}

}  // namespace volcast
