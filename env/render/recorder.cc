#include "env/render/recorder.h"

namespace armenv::render {

VideoRecorder::VideoRecorder(const mjModel* m, const std::string& path,
                             const RecorderOptions& options)
    : path_(path) {
  Status s = Renderer::Create(m, options.render, &renderer_);
  if (s.ok()) {
    s = VideoWriter::Open(path, options.render.width, options.render.height, options.video,
                          &writer_);
  }
  if (!s.ok()) error_ = s.message();
}

VideoRecorder::~VideoRecorder() {
  if (!finished_) (void)Finish();
}

void VideoRecorder::Frame(const mjData* d, const Marker* markers, int n) {
  if (failed() || finished_) return;
  const RenderOptions& o = renderer_->options();
  frame_.width = o.width;
  frame_.height = o.height;
  frame_.rgb.resize(static_cast<size_t>(o.width) * o.height * 3);
  Status s = renderer_->RenderRgb(d, markers, n, frame_.rgb.data());
  if (s.ok()) s = writer_->Write(frame_);
  if (!s.ok()) error_ = s.message();
}

Status VideoRecorder::Finish() {
  if (!finished_) {
    finished_ = true;
    if (writer_) {
      Status closed = writer_->Close();
      if (!closed.ok() && error_.empty()) error_ = closed.message();
    }
    renderer_.reset();
  }
  return error_.empty() ? Status::Ok() : Status::Error(error_);
}

}  // namespace armenv::render
