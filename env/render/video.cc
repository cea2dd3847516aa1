#include "env/render/video.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "base/io/text_io.h"

extern char** environ;

namespace armenv::render {

namespace {

constexpr size_t kMaxMessage = 2000;  // bytes of ffmpeg's message kept in an error

// (path) => lowercase extension without the dot
std::string Extension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// (fd, bytes) => 0 when all were written, else errno. SIGPIPE is blocked on this thread while
// writing and a SIGPIPE raised by it is consumed, so a dead reader is an EPIPE error only.
int WriteAll(int fd, const uint8_t* data, size_t size) {
  sigset_t pipe_set, old_set;
  sigemptyset(&pipe_set);
  sigaddset(&pipe_set, SIGPIPE);
  sigset_t pending;
  sigpending(&pending);
  const bool was_pending = sigismember(&pending, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_set, &old_set);
  int error = 0;
  while (size > 0) {
    const ssize_t n = write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      error = errno;
      break;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
  if (error == EPIPE && !was_pending) {
    const timespec zero = {0, 0};
    sigtimedwait(&pipe_set, nullptr, &zero);
  }
  pthread_sigmask(SIG_SETMASK, &old_set, nullptr);
  return error;
}

}  // namespace

Status VideoWriter::Open(const std::string& path, int width, int height,
                         const VideoOptions& options, std::unique_ptr<VideoWriter>* out) {
  out->reset();
  if (path.empty()) return Status::Error("no video file name");
  if (width < 1 || height < 1) {
    return Status::Error(path + ": frame size " + std::to_string(width) + "x" +
                         std::to_string(height) + " has no pixels");
  }
  if (!std::isfinite(options.fps) || options.fps <= 0 || options.fps > 1000) {
    return Status::Error(path + ": fps must be in (0, 1000], got " + FormatDouble(options.fps));
  }
  if (options.crf < 0 || options.crf > 51) {
    return Status::Error(path + ": crf must be in [0, 51]");
  }

  // the encoder for the container: yuv420p needs even sides, so odd sizes are padded by a pixel
  const std::string ext = Extension(path);
  std::vector<std::string> args = {
      options.ffmpeg, "-nostdin",
      "-hide_banner", "-loglevel",
      "error",        "-y",
      "-f",           "rawvideo",
      "-pix_fmt",     "rgb24",
      "-s",           std::to_string(width) + "x" + std::to_string(height),
      "-framerate",   FormatDouble(options.fps),
      "-i",           "pipe:0",
      "-an"};
  if (ext == "gif") {
    args.insert(args.end(), {"-vf", "split[a][b];[a]palettegen[p];[b][p]paletteuse"});
  } else if (ext == "webm") {
    args.insert(args.end(), {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libvpx-vp9", "-b:v",
                             "0", "-crf", std::to_string(options.crf), "-pix_fmt", "yuv420p"});
  } else if (ext == "mp4" || ext == "mkv" || ext == "mov") {
    args.insert(args.end(),
                {"-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-preset", "veryfast",
                 "-crf", std::to_string(options.crf), "-pix_fmt", "yuv420p"});
    if (ext != "mkv") args.insert(args.end(), {"-movflags", "+faststart"});
  } else {
    return Status::Error(path + ": unknown video type '." + ext +
                         "' (use .mp4, .mkv, .mov, .webm or .gif)");
  }
  args.push_back(path);

  // ffmpeg's stdin is a pipe from us; its stderr an unlinked temporary file we read at the end
  std::unique_ptr<VideoWriter> writer(new VideoWriter());
  writer->path_ = path;
  writer->width_ = width;
  writer->height_ = height;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    return Status::Error(path + ": cannot make a pipe: " + std::strerror(errno));
  }
  writer->pipe_fd_ = fds[1];
  const char* tmpdir = std::getenv("TMPDIR");
  std::string tmpl = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/armenv-ffmpeg-XXXXXX";
  writer->stderr_fd_ = mkostemp(tmpl.data(), O_CLOEXEC);
  if (writer->stderr_fd_ >= 0) unlink(tmpl.c_str());

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  if (writer->stderr_fd_ >= 0) {
    posix_spawn_file_actions_adddup2(&actions, writer->stderr_fd_, STDERR_FILENO);
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc =
      posix_spawnp(&pid, options.ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[0]);
  if (rc != 0) {
    const std::string why = rc == ENOENT ? "not found on PATH: install the Debian package ffmpeg"
                                         : std::string("cannot be started: ") + std::strerror(rc);
    return Status::Error(path + ": video encoder '" + options.ffmpeg + "' " + why);
  }
  writer->pid_ = pid;
  *out = std::move(writer);
  return Status::Ok();
}

Status VideoWriter::Write(const Image& frame) {
  if (failed_) return Status::Error(failure_);
  if (pipe_fd_ < 0) return Status::Error(path_ + ": video already closed");
  if (frame.width != width_ || frame.height != height_ ||
      frame.rgb.size() != static_cast<size_t>(width_) * height_ * 3) {
    return Status::Error(path_ + ": frame is " + std::to_string(frame.width) + "x" +
                         std::to_string(frame.height) + ", video is " + std::to_string(width_) +
                         "x" + std::to_string(height_));
  }
  if (int err = WriteAll(pipe_fd_, frame.rgb.data(), frame.rgb.size()); err != 0) {
    // the encoder is gone: collect its exit and message once, then refuse further frames
    failed_ = true;
    Status closed = Close();
    failure_ = path_ + ": video encoder stopped after " + std::to_string(frames_) + " frames (" +
               std::strerror(err) + ")" + (closed.ok() ? std::string() : ": " + closed.message());
    return Status::Error(failure_);
  }
  ++frames_;
  return Status::Ok();
}

std::string VideoWriter::FfmpegMessage() const {
  if (stderr_fd_ < 0) return "";
  std::string text;
  char buf[4096];
  if (lseek(stderr_fd_, 0, SEEK_SET) < 0) return "";
  ssize_t n;
  while ((n = read(stderr_fd_, buf, sizeof(buf))) > 0) text.append(buf, static_cast<size_t>(n));
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (text.size() > kMaxMessage) text = "..." + text.substr(text.size() - kMaxMessage);
  for (char& c : text) {
    if (c == '\n') c = ' ';
  }
  return text;
}

Status VideoWriter::Close() {
  if (pipe_fd_ >= 0) {
    close(pipe_fd_);
    pipe_fd_ = -1;
  }
  if (pid_ < 0) return failed_ ? Status::Error(failure_) : Status::Ok();
  int wstatus = 0;
  pid_t r;
  do {
    r = waitpid(pid_, &wstatus, 0);
  } while (r < 0 && errno == EINTR);
  pid_ = -1;
  const std::string message = FfmpegMessage();
  if (stderr_fd_ >= 0) {
    close(stderr_fd_);
    stderr_fd_ = -1;
  }
  if (r < 0) return Status::Error(path_ + ": lost the video encoder: " + std::strerror(errno));
  if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) {
    if (frames_ == 0) return Status::Error(path_ + ": the video has no frames");
    return Status::Ok();
  }
  const std::string how = WIFEXITED(wstatus)
                              ? "exited with status " + std::to_string(WEXITSTATUS(wstatus))
                              : "was killed by signal " + std::to_string(WTERMSIG(wstatus));
  return Status::Error(path_ + ": ffmpeg " + how + (message.empty() ? "" : ": " + message));
}

VideoWriter::~VideoWriter() {
  if (pid_ >= 0 || pipe_fd_ >= 0) (void)Close();
  if (stderr_fd_ >= 0) close(stderr_fd_);
}

}  // namespace armenv::render
