#include "env/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <mutex>
#include <shared_mutex>

#include "base/mujoco/mujoco_handles.h"

namespace armenv::render {

namespace {

// OpenGL enums and entry point we query directly (MuJoCo loads its own GL functions)
constexpr unsigned kGlMaxRenderbufferSize = 0x84E8;
constexpr unsigned kGlMaxSamples = 0x8D57;
using GlGetIntegerv = void (*)(unsigned pname, int* data);

constexpr int kMaxSamples = 16;
constexpr int kExtraGeoms = 200;    // room in the scene for the floor and its grid
constexpr int kGridHalfLines = 20;  // grid lines on each side of the centre, per axis
constexpr float kSkyTop[3] = {0.36f, 0.47f, 0.62f};      // background colour at the top row
constexpr float kSkyHorizon[3] = {0.80f, 0.85f, 0.90f};  // and at the bottom row
constexpr double kKeyLightCutoff = 70;  // degrees, half angle of the key spot light

// MuJoCo loads GL entry points into process-wide tables when a context is made: making or freeing
// a context excludes every other renderer; drawing only shares.
std::shared_mutex& GlMutex() {
  static std::shared_mutex mutex;
  return mutex;
}

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// (model) => the names of its cameras, for error messages
std::string CameraNames(const mjModel* m) {
  std::string names;
  for (int c = 0; c < m->ncam; ++c) {
    const char* name = mj_id2name(m, mjOBJ_CAMERA, c);
    names += (names.empty() ? "" : ", ") + std::string(name ? name : "(unnamed)");
  }
  return names.empty() ? "the model has none" : names;
}

// (options) => "" when usable, else what is wrong
std::string CheckOptions(const RenderOptions& o) {
  if (o.width < 1 || o.height < 1 || o.width > kMaxImageSize || o.height > kMaxImageSize) {
    return "image size " + Size(o.width, o.height) + " out of range: each side in [1, " +
           std::to_string(kMaxImageSize) + "]";
  }
  if (o.samples < 0 || o.samples > kMaxSamples) {
    return "samples " + std::to_string(o.samples) + " out of range [0, " +
           std::to_string(kMaxSamples) + "]";
  }
  if (!std::isfinite(o.azimuth) || !std::isfinite(o.elevation) || o.elevation <= -90 ||
      o.elevation >= 90) {
    return "camera angles must be finite with elevation in (-90, 90) degrees";
  }
  if (!std::isfinite(o.margin) || o.margin < 1 || o.margin > 100) {
    return "margin must be in [1, 100]";
  }
  if (!std::isfinite(o.floor_z)) return "floor height must be finite";
  if (o.shadow_size < 64 || o.shadow_size > kMaxImageSize) {
    return "shadow map size must be in [64, " + std::to_string(kMaxImageSize) + "]";
  }
  if (o.camera.empty()) return "empty camera name";
  return "";
}

// (step) => the "nice" grid spacing (1, 2 or 5 times a power of ten) nearest above it
double NiceSpacing(double step) {
  const double decade = std::pow(10.0, std::floor(std::log10(step)));
  for (double f : {1.0, 2.0, 5.0}) {
    if (f * decade >= step) return f * decade;
  }
  return 10 * decade;
}

}  // namespace

Status Renderer::Create(const mjModel* m, const RenderOptions& options,
                        std::unique_ptr<Renderer>* out) {
  out->reset();
  if (!m) return Status::Error("no model to render");
  if (std::string bad = CheckOptions(options); !bad.empty()) return Status::Error(bad);
  std::unique_ptr<Renderer> renderer(new Renderer());
  Status status = Status::Ok();
  try {
    std::unique_lock<std::shared_mutex> lock(GlMutex());
    status = renderer->Init(m, options);
  } catch (const std::exception& e) {
    status = Status::Error(std::string("renderer set-up failed: ") + e.what());
  }
  if (renderer->egl_) renderer->egl_->Release();
  if (!status.ok()) return status;
  *out = std::move(renderer);
  return Status::Ok();
}

Status Renderer::Init(const mjModel* m, const RenderOptions& options) {
  InitMujoco();
  model_ = m;
  options_ = options;

  // the camera: one of ours or one of the model's
  mjv_defaultCamera(&camera_);
  const bool free_view = options.camera == kCameraPose || options.camera == kCameraReach;
  if (!free_view) {
    const int id = mj_name2id(m, mjOBJ_CAMERA, options.camera.c_str());
    if (id < 0) {
      return Status::Error("no camera named '" + options.camera + "' (cameras: " + CameraNames(m) +
                           "; or use 'pose' or 'reach')");
    }
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = id;
  }

  // an OpenGL context current on this thread
  if (Status s = EglContext::Create(&egl_); !s.ok()) return s;
  if (Status s = egl_->MakeCurrent(); !s.ok()) return s;

  // the driver's limits
  auto get_integer = reinterpret_cast<GlGetIntegerv>(egl_->GetProcAddress("glGetIntegerv"));
  if (!get_integer) return Status::Error("the OpenGL driver has no glGetIntegerv");
  int max_size = 0, max_samples = 0;
  get_integer(kGlMaxRenderbufferSize, &max_size);
  get_integer(kGlMaxSamples, &max_samples);
  if (options.width > max_size || options.height > max_size) {
    return Status::Error("image size " + Size(options.width, options.height) +
                         " exceeds the OpenGL driver's limit " + std::to_string(max_size));
  }
  const int samples = std::min(options.samples, std::max(max_samples, 0));

  // the abstract scene: the model's geoms, body frames when asked, our decorations
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&vis_options_);
  if (options.link_frames) vis_options_.frame = mjFRAME_BODY;
  const int max_geom =
      m->ngeom + 3 * (m->nbody + m->nsite + m->ncam + m->nlight) + m->ntendon * 8 + kExtraGeoms;
  mjv_makeScene(m, &scene_, max_geom);
  scene_made_ = true;
  for (int g = 0; g < m->ngeom; ++g) model_has_floor_ |= m->geom_type[g] == mjGEOM_PLANE;

  // OpenGL resources: MuJoCo sizes its offscreen buffer from the model's visual settings, so it
  // gets a shallow copy of the model struct with ours (the arrays are shared and only read)
  mjModel sized = *m;
  sized.vis.global.offwidth = options.width;
  sized.vis.global.offheight = options.height;
  sized.vis.quality.offsamples = samples;
  sized.vis.quality.shadowsize = options.shadow_size;
  mjr_defaultContext(&context_);
  mjr_makeContext(&sized, &context_, mjFONTSCALE_50);
  context_made_ = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    return Status::Error("MuJoCo could not select its offscreen framebuffer");
  }
  if (context_.offWidth != options.width || context_.offHeight != options.height) {
    return Status::Error("offscreen buffer is " + Size(context_.offWidth, context_.offHeight) +
                         ", expected " + Size(options.width, options.height));
  }
  if (int err = mjr_getError(); err != 0) {
    return Status::Error("OpenGL error " + std::to_string(err) + " while setting up");
  }
  pixels_.assign(static_cast<size_t>(options.width) * options.height * 3, 0);
  depth_.assign(static_cast<size_t>(options.width) * options.height, 0);

  // the fixed "reach" view is computed once, at the model's reference pose
  if (options.camera == kCameraReach) {
    DataPtr d = MakeData(m);
    mj_kinematics(m, d.get());
    reach_box_ = ReachBounds(m, d.get(), options.floor_z);
    view_ =
        FitBox(reach_box_, m->vis.global.fovy, static_cast<double>(options.width) / options.height,
               options.azimuth, options.elevation, options.margin);
  }
  return Status::Ok();
}

Renderer::~Renderer() {
  if (!egl_) return;
  // free MuJoCo's GL objects in their own context
  try {
    std::unique_lock<std::shared_mutex> lock(GlMutex());
    if (context_made_ && egl_->MakeCurrent().ok()) mjr_freeContext(&context_);
    egl_->Release();
  } catch (const std::exception&) {
    // nothing more can be done here; the context itself goes with egl_
  }
  if (scene_made_) mjv_freeScene(&scene_);
}

void Renderer::AddDecorations(const Box& box) {
  // the size and centre of what is framed place the floor, its grid and the light
  double center[3], scale = 1e-2;
  for (int k = 0; k < 3; ++k) {
    center[k] = 0.5 * (box.lo[k] + box.hi[k]);
    scale = std::max(scale, 0.5 * (box.hi[k] - box.lo[k]));
  }

  // a floor with a grid, unless the model brings its own
  if (options_.floor && !model_has_floor_ && scene_.ngeom < scene_.maxgeom) {
    const double extent = 12 * scale;
    const mjtNum size[3] = {extent, extent, 0.1 * extent};
    const mjtNum pos[3] = {center[0], center[1], options_.floor_z};
    const float rgba[4] = {0.78f, 0.80f, 0.82f, 1};
    mjvGeom* g = scene_.geoms + scene_.ngeom;
    mjv_initGeom(g, mjGEOM_PLANE, size, pos, nullptr, rgba);
    g->category = mjCAT_DECOR;
    g->specular = 0.1f;
    g->segid = scene_.ngeom++;

    // grid lines: thin flat boxes lying on the floor
    const double spacing = NiceSpacing(scale / 3);
    const int half_count = std::min(static_cast<int>(extent / spacing), kGridHalfLines);
    const float line_rgba[4] = {0.45f, 0.47f, 0.50f, 1};
    const double half_width = 0.012 * spacing, half_length = half_count * spacing;
    const double cx = std::round(center[0] / spacing) * spacing;
    const double cy = std::round(center[1] / spacing) * spacing;
    for (int axis = 0; axis < 2; ++axis) {
      for (int k = -half_count; k <= half_count && scene_.ngeom < scene_.maxgeom; ++k) {
        mjtNum line_pos[3] = {cx, cy, options_.floor_z};
        mjtNum line_size[3] = {half_length, half_length, 1e-4 * scale};
        line_pos[axis] += k * spacing;
        line_size[axis] = half_width;
        mjvGeom* line = scene_.geoms + scene_.ngeom;
        mjv_initGeom(line, mjGEOM_BOX, line_size, line_pos, nullptr, line_rgba);
        line->category = mjCAT_DECOR;
        line->specular = 0;
        line->segid = scene_.ngeom++;
      }
    }
  }

  // a key spot light above and in front of the arm, casting shadows
  if (options_.lights && scene_.nlight < mjMAXLIGHT) {
    mjvLight* light = scene_.lights + scene_.nlight++;
    std::memset(light, 0, sizeof(*light));
    const double az = (options_.azimuth + 30) * 3.14159265358979323846 / 180.0;
    const float dir[3] = {static_cast<float>(0.5 * std::cos(az)),
                          static_cast<float>(0.5 * std::sin(az)), -1.0f};
    const float norm = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    const double height = 4 * scale;
    for (int k = 0; k < 3; ++k) {
      light->dir[k] = dir[k] / norm;
      light->pos[k] = static_cast<float>(center[k] - height * light->dir[k]);
    }
    light->attenuation[0] = 1;
    light->cutoff = kKeyLightCutoff;
    light->exponent = 2;
    for (int k = 0; k < 3; ++k) {
      light->ambient[k] = 0.1f;
      light->diffuse[k] = 0.6f;
      light->specular[k] = 0.3f;
    }
    light->headlight = 0;
    light->directional = 0;
    light->castshadow = options_.shadows ? 1 : 0;
  }
}

Status Renderer::Draw(const mjData* d, bool segmentation, const Marker* markers, int n) {
  if (!d) return Status::Error("no data to render");
  try {
    std::shared_lock<std::shared_mutex> lock(GlMutex());
    if (Status s = egl_->MakeCurrent(); !s.ok()) return s;

    // the free views follow the arm ("pose") or stay where Init put them ("reach")
    const mjModel* m = model_;
    const Box box =
        options_.camera == kCameraReach ? reach_box_ : PoseBounds(m, d, vis_options_.geomgroup);
    if (options_.camera == kCameraPose) {
      view_ = FitBox(box, m->vis.global.fovy, static_cast<double>(options_.width) / options_.height,
                     options_.azimuth, options_.elevation, options_.margin);
    }
    if (camera_.type == mjCAMERA_FREE) {
      for (int k = 0; k < 3; ++k) camera_.lookat[k] = view_.lookat[k];
      camera_.distance = view_.distance;
      camera_.azimuth = view_.azimuth;
      camera_.elevation = view_.elevation;
    }

    // MuJoCo 2.2 declares the data non-const here but only reads it when no perturbation is given
    mjv_updateScene(m, const_cast<mjData*>(d), &vis_options_, nullptr, &camera_, mjCAT_ALL,
                    &scene_);
    AddDecorations(box);
    for (int i = 0; i < n && scene_.ngeom < scene_.maxgeom; ++i) {
      const mjtNum size[3] = {markers[i].radius, markers[i].radius, markers[i].radius};
      mjvGeom* g = scene_.geoms + scene_.ngeom;
      mjv_initGeom(g, mjGEOM_SPHERE, size, markers[i].pos, nullptr, markers[i].rgba);
      g->category = mjCAT_DECOR;
      g->emission = 0.3f;
      g->segid = scene_.ngeom++;
    }
    scene_.flags[mjRND_SHADOW] = options_.shadows && !segmentation;
    scene_.flags[mjRND_SEGMENT] = segmentation;
    scene_.flags[mjRND_IDCOLOR] = segmentation;

    const mjrRect viewport = {0, 0, options_.width, options_.height};
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    mjr_render(viewport, &scene_, &context_);
    mjr_readPixels(pixels_.data(), segmentation ? nullptr : depth_.data(), viewport, &context_);
    const int err = mjr_getError();
    egl_->Release();
    if (err != 0) return Status::Error("OpenGL error " + std::to_string(err) + " while rendering");
  } catch (const std::exception& e) {
    egl_->Release();
    return Status::Error(std::string("rendering failed: ") + e.what());
  }
  return Status::Ok();
}

RenderOptions ObservationRenderOptions(int width, int height) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.camera = kCameraReach;
  o.samples = 0;
  o.shadows = false;
  return o;
}

Status Renderer::Render(const mjData* d, Image* image) {
  image->width = options_.width;
  image->height = options_.height;
  image->rgb.resize(static_cast<size_t>(options_.width) * options_.height * 3);
  return RenderRgb(d, image->rgb.data());
}

Status Renderer::RenderRgb(const mjData* d, uint8_t* rgb) { return RenderRgb(d, nullptr, 0, rgb); }

Status Renderer::RenderRgb(const mjData* d, const Marker* markers, int n, uint8_t* rgb) {
  if (!rgb) return Status::Error("no output buffer");
  if (Status s = Draw(d, false, markers, n); !s.ok()) return s;
  // OpenGL reads bottom-up; images are top-down. Where nothing was drawn (depth at the far
  // plane) a sky gradient replaces MuJoCo's black background.
  const int w = options_.width, h = options_.height;
  const size_t row = static_cast<size_t>(w) * 3;
  for (int y = 0; y < h; ++y) {
    const uint8_t* src = pixels_.data() + row * (h - 1 - y);
    const float* depth = depth_.data() + static_cast<size_t>(w) * (h - 1 - y);
    uint8_t* dst = rgb + row * y;
    std::memcpy(dst, src, row);
    const float t = h > 1 ? static_cast<float>(y) / (h - 1) : 0.f;
    uint8_t sky[3];
    for (int k = 0; k < 3; ++k) {
      sky[k] = static_cast<uint8_t>(255.f * (kSkyTop[k] + t * (kSkyHorizon[k] - kSkyTop[k])));
    }
    for (int x = 0; x < w; ++x) {
      if (depth[x] >= 1.0f) std::memcpy(dst + 3 * x, sky, 3);
    }
  }
  return Status::Ok();
}

Status Renderer::RenderSegmentation(const mjData* d, std::vector<int>* geom_ids) {
  if (options_.samples != 0) {
    return Status::Error("segmentation needs a renderer made with samples = 0");
  }
  if (Status s = Draw(d, true); !s.ok()) return s;
  // each scene geom is drawn in the colour (segid + 1), background 0
  const int w = options_.width, h = options_.height;
  geom_ids->assign(static_cast<size_t>(w) * h, -1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t* p = pixels_.data() + 3 * (static_cast<size_t>(h - 1 - y) * w + x);
      const int color = p[0] | (p[1] << 8) | (p[2] << 16);
      const int seg = color - 1;
      if (seg < 0 || seg >= scene_.ngeom) continue;
      const mjvGeom& g = scene_.geoms[seg];
      if (g.objtype == mjOBJ_GEOM) (*geom_ids)[static_cast<size_t>(y) * w + x] = g.objid;
    }
  }
  return Status::Ok();
}

}  // namespace armenv::render
