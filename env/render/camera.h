// Camera observations of a simulation: an adapter that turns a model's state (a `const mjData*`,
// positions current) into RGB bytes of a fixed size, for pixel-based agents, the LCM server's
// image replies and the rollout datasets. It knows nothing of envs or batches: whoever owns the
// data hands it in, so env/sim needs no rendering and one camera can draw many envs' states.
//
//   std::unique_ptr<Camera> camera;
//   if (Status s = Camera::Create(arm->mj(), ObservationRenderOptions(84, 84), &camera); !s.ok())
//     report(s.message());
//   std::vector<uint8_t> rgb(camera->image_size());
//   if (Status s = camera->Observe(env.data(), rgb.data()); !s.ok()) report(s.message());
//
// Like the Renderer underneath: nothing throws, the model must outlive the camera, the data is
// only read, one camera is used by one thread at a time, and Observe allocates nothing.
#pragma once

#include <mujoco/mujoco.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "env/render/renderer.h"
#include "env/render/status.h"

namespace armenv::render {

class Camera {
 public:
  // (model, options) => a camera drawing that model's states at options' size and view (the
  // Renderer's errors: no EGL, a size out of range, an unknown camera, MuJoCo or OpenGL failing)
  [[nodiscard]] static Status Create(const mjModel* m, const RenderOptions& options,
                                     std::unique_ptr<Camera>* out);

  int width() const { return renderer_->options().width; }
  int height() const { return renderer_->options().height; }
  const std::string& name() const { return renderer_->options().camera; }  // "reach", ...
  size_t image_size() const;  // bytes of one image: height x width x 3
  const RenderOptions& options() const { return renderer_->options(); }
  // the free camera of the last "pose" image or the fixed "reach" view (to size markers)
  const FreeView& view() const { return renderer_->view(); }

  // (data of the model, positions current; rgb (image_size() bytes)) => the state's image, row 0
  // at the top; the markers (n, may be 0) drawn on top. An error for a null argument or a failed
  // rendering, and `rgb` is then unspecified.
  [[nodiscard]] Status Observe(const mjData* d, uint8_t* rgb);
  [[nodiscard]] Status Observe(const mjData* d, const Marker* markers, int n, uint8_t* rgb);

 private:
  explicit Camera(std::unique_ptr<Renderer> renderer) : renderer_(std::move(renderer)) {}
  std::unique_ptr<Renderer> renderer_;
};

}  // namespace armenv::render
