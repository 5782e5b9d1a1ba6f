#include "volcast_movie.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

#include "volcast/error.h"

using namespace volcast;

namespace {

std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/'), dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// $VOLCAST_FFMPEG, else the first executable ffmpeg on PATH; empty when there is none
std::string find_ffmpeg() {
  if (const char* given = std::getenv("VOLCAST_FFMPEG"); given && *given) {
    if (::access(given, X_OK) != 0)
      throw InputError(std::string("VOLCAST_FFMPEG '") + given + "' is not an executable (" + std::strerror(errno) +
                       "): unset it to use ffmpeg on PATH");
    return given;
  }
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (std::size_t start = 0; start <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string candidate = (end > start ? dirs.substr(start, end - start) : ".") + "/ffmpeg";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

// The codec arguments of a container (the frame padded to even sides, which H.264 and VP9's
// 4:2:0 need; a GIF gets a palette made from its own frames)
std::vector<std::string> codec_arguments(const std::string& format) {
  if (format == "mp4")
    return {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "18",
            "-movflags", "+faststart", "-f", "mp4"};
  if (format == "webm")
    return {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libvpx-vp9", "-pix_fmt", "yuv420p", "-b:v", "0",
            "-crf", "32", "-f", "webm"};
  return {"-vf", "split[a][b];[a]palettegen[p];[b][p]paletteuse", "-f", "gif"};
}

}  // namespace

bool is_movie(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == "mp4" || e == "webm" || e == "gif";
}

void add_movie_options(CLI::App& render, RenderArgs& r) {
  render.add_option("--fps", r.fps, "frames a second of a movie (-o OUT.mp4, .webm or .gif with --frames), 1 to 120")
      ->check(CLI::Range(1, 120));
}

void check_movie(const RenderArgs& a, bool batch) {
  const std::string what = "-o '" + a.output + "'";
  if (!batch)
    throw InputError(what + ": a movie is a batch of frames: give --frames (orbit:36, ...) or --time all, or name an "
                            ".exr for one frame");
  if (!a.shard.empty())
    throw InputError(what + ": a movie holds every frame in order; a --shard renders some of them: write the "
                            "shards' frames as PNGs (--png OUT.png) and join them with ffmpeg");
  if (find_ffmpeg().empty())
    throw InputError(what + ": writing a movie needs the ffmpeg program, found neither at $VOLCAST_FFMPEG nor on "
                            "PATH (Debian: apt-get install ffmpeg); or write the frames as PNGs (--png OUT.png)");
}

MovieWriter::MovieWriter(const std::string& path, int fps) : path_(path), format_(lower_extension(path)), fps_(fps) {}

MovieWriter::~MovieWriter() {
  if (pid_ > 0) stop();
  if (!log_.empty()) ::unlink(log_.c_str());
}

void MovieWriter::start(const std::string& temp, int width, int height) {
  width_ = width, height_ = height;
  char log[] = "/tmp/volcast-ffmpeg-XXXXXX";
  const int err = ::mkstemp(log);
  if (err < 0) throw RuntimeError("-o '" + path_ + "': cannot make a log file for ffmpeg: " + std::strerror(errno));
  log_ = log;
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) throw RuntimeError("-o '" + path_ + "': cannot open a pipe to ffmpeg: " + std::strerror(errno));
  const std::string ffmpeg = find_ffmpeg();
  std::vector<std::string> args = {ffmpeg, "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt",
                                   "rgb24", "-video_size", std::to_string(width) + "x" + std::to_string(height),
                                   "-framerate", std::to_string(fps_), "-i", "pipe:0"};
  for (const std::string& c : codec_arguments(format_)) args.push_back(c);
  args.push_back(temp);
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ < 0) throw RuntimeError("-o '" + path_ + "': cannot start ffmpeg: " + std::strerror(errno));
  if (pid_ == 0) {
    ::dup2(pipe_fds[0], 0);
    ::dup2(err, 2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) ::dup2(null, 1);
    ::close(pipe_fds[1]);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  ::close(pipe_fds[0]);
  ::close(err);
  in_ = pipe_fds[1];
}

void MovieWriter::add(const std::vector<std::uint8_t>& rgb, int width, int height) {
  if (width != width_ || height != height_)
    throw InputError("-o '" + path_ + "': a movie's frames have one size; this frame is " + std::to_string(width) + "x" +
                     std::to_string(height) + ", the first " + std::to_string(width_) + "x" + std::to_string(height_));
  // (a stopped ffmpeg is an error here, not a SIGPIPE that kills the CLI)
  struct sigaction ignore {}, before {};
  ignore.sa_handler = SIG_IGN;
  ::sigaction(SIGPIPE, &ignore, &before);
  std::size_t done = 0;
  while (done < rgb.size()) {
    const ssize_t n = ::write(in_, rgb.data() + done, rgb.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += std::size_t(n);
  }
  ::sigaction(SIGPIPE, &before, nullptr);
  if (done < rgb.size()) finish("before it took every frame");
}

void MovieWriter::finish(const char* when) {
  ::close(in_);
  in_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || *when)
    throw RuntimeError("-o '" + path_ + "': ffmpeg failed" + (*when ? std::string(" ") + when : "") + " (" +
                       (WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                          : "signal " + std::to_string(WTERMSIG(status))) +
                       "): " + message());
}

std::string MovieWriter::message() const {
  std::ifstream in(log_);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  return text.empty() ? "it said nothing" : text.substr(0, 2000);
}

void MovieWriter::stop() {
  if (in_ >= 0) ::close(in_), in_ = -1;
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }
}
