#include "env/render/camera.h"

#include <utility>

namespace armenv::render {

Status Camera::Create(const mjModel* m, const RenderOptions& options,
                      std::unique_ptr<Camera>* out) {
  if (!out) return Status::Error("no camera to create");
  std::unique_ptr<Renderer> renderer;
  if (Status s = Renderer::Create(m, options, &renderer); !s.ok()) return s;
  out->reset(new Camera(std::move(renderer)));
  return Status::Ok();
}

size_t Camera::image_size() const { return static_cast<size_t>(width()) * height() * 3; }

Status Camera::Observe(const mjData* d, uint8_t* rgb) { return Observe(d, nullptr, 0, rgb); }

Status Camera::Observe(const mjData* d, const Marker* markers, int n, uint8_t* rgb) {
  if (!d) return Status::Error("no state to observe (null mjData)");
  return renderer_->RenderRgb(d, markers, n, rgb);
}

}  // namespace armenv::render
