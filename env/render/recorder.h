// Recording an episode to a video file: a Renderer and a VideoWriter behind one object whose
// failures are sticky and never interrupt the caller. A rollout calls Frame() after each step and
// Finish() at the end; if anything failed (no EGL, no ffmpeg, a full disk), Frame() became a
// no-op at that point and Finish() returns the first error, while the rollout itself went on.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "env/render/renderer.h"
#include "env/render/status.h"
#include "env/render/video.h"

namespace armenv::render {

struct RecorderOptions {
  // size, camera ("reach": fixed view), ...: like observations, at 640x480
  RenderOptions render = ObservationRenderOptions(640, 480);
  VideoOptions video;  // fps, quality, encoder program
};

class VideoRecorder {
 public:
  // (model, output file, options) => recorder; set-up errors are kept for Finish()
  VideoRecorder(const mjModel* m, const std::string& path, const RecorderOptions& options);
  ~VideoRecorder();

  // (data after a step, markers (n, may be 0): spheres drawn on top, e.g. the task's goal) =>
  // one frame rendered and encoded; does nothing after a failure
  void Frame(const mjData* d, const Marker* markers = nullptr, int n = 0);
  // () => the file closed; the first error of the whole recording, or ok
  [[nodiscard]] Status Finish();

  bool failed() const { return !error_.empty(); }
  int frames() const { return writer_ ? writer_->frames() : 0; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<VideoWriter> writer_;
  Image frame_;
  std::string error_;  // first failure, "" while all is well
  bool finished_ = false;
};

}  // namespace armenv::render
