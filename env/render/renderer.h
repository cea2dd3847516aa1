// Offscreen pictures of a MuJoCo model: a Renderer owns an EGL context, MuJoCo's abstract scene
// (mjvScene) and its OpenGL resources (mjrContext), and turns an mjData into an RGB image.
//
//   std::unique_ptr<Renderer> renderer;
//   if (Status s = Renderer::Create(model, options, &renderer); !s.ok()) report(s.message());
//   Image image;
//   if (Status s = renderer->Render(data, &image); !s.ok()) report(s.message());
//
// Nothing here throws or aborts: every failure is a Status. The model must outlive the renderer
// and is never modified. One renderer is used by one thread at a time (any thread: each call
// makes the context current and releases it); different renderers may render concurrently.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "env/render/egl_context.h"
#include "env/render/framing.h"
#include "env/render/image.h"
#include "env/render/status.h"

namespace armenv::render {

// camera names with a meaning of their own (any other name is a camera of the model)
inline constexpr char kCameraPose[] = "pose";    // frames the arm at the pose being rendered
inline constexpr char kCameraReach[] = "reach";  // frames all the arm can reach (fixed view)

struct RenderOptions {
  int width = 640;   // image width, pixels, in [1, kMaxImageSize]
  int height = 480;  // image height, pixels, in [1, kMaxImageSize]
  // "pose", "reach" or the name of a camera in the model
  std::string camera = kCameraPose;
  double azimuth = 135;      // degrees, for "pose" and "reach"
  double elevation = -25;    // degrees, for "pose" and "reach" (negative looks down)
  double margin = 1.08;      // >= 1: empty border around the framed box, as a factor
  bool floor = true;         // add a floor at floor_z, unless the model has a plane of its own
  double floor_z = 0;        // m
  bool lights = true;        // add a key light from above (the model's headlight and lights stay)
  bool shadows = true;       // the key light casts shadows
  int shadow_size = 1024;    // shadow map side, pixels
  bool link_frames = false;  // draw each body's frame (x red, y green, z blue)
  int samples = 4;           // multisampling (anti-aliasing) samples, 0 = off
};

inline constexpr int kMaxImageSize = 8192;  // pixels, either side

// a sphere drawn into the scene on top of the model (a task's goal, say); not part of the model,
// so it casts no shadow and has no geom id in segmentations
struct Marker {
  double pos[3] = {0, 0, 0};  // world frame, m
  double radius = 0.02;       // m
  float rgba[4] = {1, 0.1f, 0.1f, 1};
};

// (width, height) => the settings for camera observations: the fixed "reach" view, no
// anti-aliasing, no shadows (the cheapest frames; docs/rendering.md's figures)
RenderOptions ObservationRenderOptions(int width = 84, int height = 84);

class Renderer {
 public:
  // (model, options) => a renderer ready to draw that model. Errors: no EGL (the message says
  // what to install), a size out of range, an unknown camera, MuJoCo or OpenGL failing.
  [[nodiscard]] static Status Create(const mjModel* m, const RenderOptions& options,
                                     std::unique_ptr<Renderer>* out);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // (data of this model, positions current: mj_kinematics or any later stage run) => RGB image
  // of options().width x options().height. The data is only read.
  [[nodiscard]] Status Render(const mjData* d, Image* image);
  // (data) => the same image written to `rgb` (height x width x 3 bytes, row 0 at the top),
  // without allocating
  [[nodiscard]] Status RenderRgb(const mjData* d, uint8_t* rgb);
  // (data, markers (n)) => the same with the markers drawn as spheres, without allocating
  [[nodiscard]] Status RenderRgb(const mjData* d, const Marker* markers, int n, uint8_t* rgb);

  // (data) => per-pixel model geom id (height x width, row 0 at the top; -1 for background,
  // floor and decorations). Needs options.samples == 0 (anti-aliasing blends ids).
  [[nodiscard]] Status RenderSegmentation(const mjData* d, std::vector<int>* geom_ids);

  const RenderOptions& options() const { return options_; }
  const mjModel* model() const { return model_; }
  // the free camera used for the last "pose" or the fixed "reach" view
  const FreeView& view() const { return view_; }

 private:
  Renderer() = default;
  Status Init(const mjModel* m, const RenderOptions& options);
  // (data, segmentation) => scene updated, drawn and read back bottom-up into pixels_
  Status Draw(const mjData* d, bool segmentation, const Marker* markers = nullptr, int n = 0);
  // (framed box) => floor, grid and key light added to the scene
  void AddDecorations(const Box& box);

  const mjModel* model_ = nullptr;
  RenderOptions options_;
  std::unique_ptr<EglContext> egl_;
  bool scene_made_ = false;
  bool context_made_ = false;
  mjvScene scene_;
  mjrContext context_;
  mjvOption vis_options_;
  mjvCamera camera_;
  FreeView view_;
  Box reach_box_;
  bool model_has_floor_ = false;
  std::vector<uint8_t> pixels_;  // readback, bottom row first (height x width x 3)
  std::vector<float> depth_;     // depth readback in [0, 1], bottom row first (height x width)
};

}  // namespace armenv::render
