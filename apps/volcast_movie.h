// Movies from a batch of frames (apps/volcast_movie.cpp): `-o OUT.mp4 | .webm | .gif` with
// --frames or --time all writes one movie, each frame's 8-bit sRGB image (what --png writes)
// piped to the ffmpeg program (found at run time: $VOLCAST_FFMPEG, else ffmpeg on PATH),
// through the output's temporary, so a failed render leaves no movie and an existing file as it was.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "volcast_render.h"

// Whether `path` names a movie: .mp4, .webm or .gif (any case)
bool is_movie(const std::string& path);
// --fps, filling `r`
void add_movie_options(CLI::App& render, RenderArgs& r);
// Refuses a movie that cannot be made (InputError, before rendering): one frame, a shard of a
// batch, a data-parallel frame's other ranks aside, no ffmpeg (naming the Debian package)
void check_movie(const RenderArgs& a, bool batch);

class MovieWriter {
 public:
  // `path`'s extension picks the container and codec: H.264 in MP4, VP9 in WebM, a GIF with
  // its own palette
  MovieWriter(const std::string& path, int fps);
  ~MovieWriter();  // an unfinished ffmpeg is stopped (its file is the output's temporary)
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;

  // Starts ffmpeg writing to `temp` at the first frame's size
  void start(const std::string& temp, int width, int height);
  bool started() const { return pid_ > 0; }
  // One frame: width x height x 3 bytes of sRGB; RuntimeError when ffmpeg has stopped
  void add(const std::vector<std::uint8_t>& rgb, int width, int height);
  // Ends the movie: RuntimeError with ffmpeg's own message when it failed (or, with `when`,
  // when it stopped early: "before it took every frame")
  void finish(const char* when = "");

 private:
  std::string path_, format_;
  int fps_;
  int width_ = 0, height_ = 0;
  pid_t pid_ = -1;
  int in_ = -1;            // ffmpeg's standard input
  std::string log_;        // its standard error, a temporary file
  std::string message() const;
  void stop();
};
