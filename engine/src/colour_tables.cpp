// Colour table files as label maps (volcast/colormaps.h, read_colour_table): mricron's binary
// .lut, ITK-SNAP's and 3D Slicer's text tables.
#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "volcast/colormaps.h"
#include "volcast/error.h"

namespace volcast {

namespace {

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

bool number(const std::string& s, double* out) {
  std::size_t used = 0;
  try {
    *out = std::stod(s, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == s.size() && std::isfinite(*out);
}

// The words of a line, a "quoted name" one word
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string w;
  while (in >> w) {
    if (w.front() == '"') {
      std::string rest;
      while (w.size() < 2 || w.back() != '"') {
        if (!(in >> rest)) break;
        w += " " + rest;
      }
    }
    out.push_back(w);
  }
  return out;
}

// One line of a text table: label -> rgba
void read_line(const std::vector<std::string>& w, const std::string& at, std::map<std::int64_t, Rgba>& labels) {
  double index = 0;
  if (!number(w[0], &index) || index != std::floor(index) || std::abs(index) > 65535)
    throw InputError(at + ": expected a label (an integer) first, got '" + w[0] + "'");
  double v[4] = {0, 0, 0, 1};
  double probe = 0;
  const bool slicer = w.size() > 1 && !number(w[1], &probe);  // index name r g b [a]
  const std::size_t first = slicer ? 2 : 1;
  if (w.size() < first + 3)
    throw InputError(at + ": expected `index r g b [a] [\"name\"]` (ITK-SNAP) or `index name r g b [a]` (3D Slicer)");
  std::size_t given = 0;
  for (; given < 4 && first + given < w.size() && number(w[first + given], &v[given]); ++given) {}
  if (given < 3) throw InputError(at + ": expected three colour values r g b from 0 to 255 after the label");
  for (int c = 0; c < 3; ++c)
    if (!(v[c] >= 0 && v[c] <= 255))
      throw InputError(at + ": colour " + std::string(1, "rgb"[c]) + " = " + w[first + std::size_t(c)] +
                       ": expected 0 to 255");
  double a = given == 4 ? (slicer ? v[3] / 255 : v[3]) : 1.0;
  if (!(a >= 0 && a <= 1))
    throw InputError(at + ": opacity " + w[first + 3] + ": expected " + (slicer ? "0 to 255" : "0 to 1"));
  // ITK-SNAP's visibility after the opacity: 0 hides the label
  double visible = 1;
  if (!slicer && given == 4 && first + 4 < w.size() && number(w[first + 4], &visible) && visible == 0) a = 0;
  labels[std::int64_t(index)] = {srgb_to_linear(v[0] / 255), srgb_to_linear(v[1] / 255), srgb_to_linear(v[2] / 255), a};
}

}  // namespace

TransferFunction read_colour_table(const std::string& path, double unit) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
    throw InputError(path + ": cannot read the colour table: no such file (or not a regular file)");
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::map<std::int64_t, Rgba> labels;
  bool text = true;
  for (unsigned char c : bytes) text = text && (c == '\n' || c == '\r' || c == '\t' || (c >= 32 && c < 127));
  if (bytes.size() == 768 && !text) {
    // mricron: 256 red, 256 green, 256 blue
    for (int i = 1; i < 256; ++i) {
      auto c = [&](int plane) { return srgb_to_linear(double(static_cast<unsigned char>(bytes[std::size_t(256 * plane + i)])) / 255); };
      labels[i] = {c(0), c(1), c(2), 1.0};
    }
    return TransferFunction::from_labels(std::move(labels), unit);
  }
  if (!text)
    throw InputError(path + ": not a colour table: mricron's .lut is 768 bytes (256 red, 256 green, 256 blue), this "
                     "file " + std::to_string(bytes.size()) + " bytes of binary data; ITK-SNAP's and 3D Slicer's are text");
  std::istringstream lines(bytes);
  std::string line;
  for (int n = 1; std::getline(lines, line); ++n) {
    if (const std::size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    const std::vector<std::string> w = words(line);
    if (!w.empty()) read_line(w, path + ": line " + std::to_string(n), labels);
  }
  if (labels.empty()) throw InputError(path + ": the colour table lists no labels");
  return TransferFunction::from_labels(std::move(labels), unit);
}

}  // namespace volcast
