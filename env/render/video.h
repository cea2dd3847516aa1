// Videos from rendered frames: raw RGB frames piped to an ffmpeg child process, which encodes
// them (H.264 in .mp4/.mkv/.mov, VP9 in .webm, or an animated .gif, chosen by the file name).
//
// A failing encoder never takes the caller down: a missing ffmpeg, a bad path or ffmpeg dying
// mid-video become Status errors that quote ffmpeg's own message; SIGPIPE is never raised.
#pragma once

#include <sys/types.h>

#include <memory>
#include <string>

#include "env/render/image.h"
#include "env/render/status.h"

namespace armenv::render {

struct VideoOptions {
  double fps = 50;                // frames per second of the file, (0, 1000]
  int crf = 23;                   // quality for H.264/VP9, lower is better, [0, 51]
  std::string ffmpeg = "ffmpeg";  // program to run, looked up on PATH
};

class VideoWriter {
 public:
  // (output path, frame size in pixels, options) => ffmpeg started and waiting for frames.
  // Errors: ffmpeg not installed (says to install it), bad size or fps.
  [[nodiscard]] static Status Open(const std::string& path, int width, int height,
                                   const VideoOptions& options, std::unique_ptr<VideoWriter>* out);
  // closes the pipe and waits for ffmpeg if Close() was not called (its result is lost)
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // (frame of the size given to Open) => appended to the video
  [[nodiscard]] Status Write(const Image& frame);
  // () => ffmpeg finished and the file complete; an error quotes ffmpeg's message
  [[nodiscard]] Status Close();

  int frames() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  VideoWriter() = default;
  // () => what ffmpeg wrote to its error stream (last lines)
  std::string FfmpegMessage() const;

  std::string path_;
  int width_ = 0, height_ = 0;
  int frames_ = 0;
  pid_t pid_ = -1;
  int pipe_fd_ = -1;    // write end of ffmpeg's stdin
  int stderr_fd_ = -1;  // ffmpeg's error stream, an unlinked temporary file
  bool failed_ = false;
  std::string failure_;
};

}  // namespace armenv::render
