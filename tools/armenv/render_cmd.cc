// armenv render: a still picture of a model at a pose, rendered offscreen (EGL, no display).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "base/io/text_io.h"
#include "base/mujoco/mujoco_handles.h"
#include "env/render/renderer.h"
#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;

int RunRender(int argc, char** argv, int first) {
  std::string model_path, out_path, config_path;
  std::vector<double> q;
  int seed = 0;
  armenv::render::RenderOptions options;
  bool frames = false, no_floor = false, no_shadows = false;
  armenv::cli::FlagParser flags(
      "armenv render",
      "armenv render --model MJCF [--config ENV.yaml [--seed S]] [--q Q1,Q2,...] "
      "[--camera pose|reach|NAME] [--width W] [--height H] [--frames] -o OUT.png");
  flags.AddString("model", &model_path, "MJCF file of the robot (required)");
  flags.AddDoubleList("q", &q,
                      "joint positions (qpos, nq numbers: rad for hinges, m for slides); "
                      "default the model's qpos0");
  flags.AddString("camera", &options.camera,
                  "'pose' frames the arm at this pose (default), 'reach' frames all it can "
                  "reach, any other name is a camera of the model");
  flags.AddString("config", &config_path,
                  "env config YAML: its scene (table, objects, obstacles) is composed into the "
                  "model and the objects placed as a reset with --seed places them");
  flags.AddInt("seed", &seed,
               "the reset seed that places the scene's objects (--config), default 0");
  flags.AddDouble("azimuth", &options.azimuth, "view azimuth, degrees (pose/reach), default 135");
  flags.AddDouble("elevation", &options.elevation,
                  "view elevation, degrees, negative looks down (pose/reach), default -25");
  flags.AddInt("width", &options.width, "image width, pixels, default 640");
  flags.AddInt("height", &options.height, "image height, pixels, default 480");
  flags.AddInt("samples", &options.samples, "anti-aliasing samples, 0 = off, default 4");
  flags.AddBool("frames", &frames, "draw each link's frame (x red, y green, z blue)");
  flags.AddBool("no-floor", &no_floor, "no floor (a model's own plane is always drawn)");
  flags.AddDouble("floor-z", &options.floor_z, "floor height, m, default 0");
  flags.AddBool("no-shadows", &no_shadows, "no shadows");
  flags.AddString("out", &out_path, "output PNG file (required; -o)");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (model_path.empty()) return flags.UsageError("--model is required");
  if (out_path.empty()) return flags.UsageError("-o/--out is required");
  options.link_frames = frames;
  options.floor = !no_floor;
  options.shadows = !no_shadows;

  // the model at the requested pose; with a config, the env's model (its scene composed) and
  // the state a reset with the seed gives (the objects placed)
  armenv::ModelPtr model;
  std::shared_ptr<const armenv::sim::ArmModel> arm;
  std::unique_ptr<armenv::sim::Env> env;
  if (!config_path.empty()) {
    try {
      arm =
          armenv::sim::ArmModel::Load(model_path, "", armenv::sim::LoadEnvConfigFile(config_path));
      env = std::make_unique<armenv::sim::Env>(arm);
      env->Reset(static_cast<uint64_t>(seed));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "armenv render: %s\n", e.what());
      return kExitInvalidInput;
    }
    model.reset(mj_copyModel(nullptr, arm->mj()));
  } else {
    model = armenv::LoadModelFile(model_path);
  }
  armenv::DataPtr data = armenv::MakeData(model.get());
  if (env) {
    mju_copy(data->qpos, env->data()->qpos, model->nq);
    if (flags.Given("q")) {
      // the objects stay where the reset put them
      for (const auto& o : arm->physics().objects) {
        for (int i = 0; i < 7 && o.qpos_adr + i < static_cast<int>(q.size()); ++i) {
          q[o.qpos_adr + i] = env->data()->qpos[o.qpos_adr + i];
        }
      }
    }
  }
  if (flags.Given("q")) {
    if (static_cast<int>(q.size()) != model->nq) {
      std::fprintf(stderr, "armenv render: --q: %s has nq = %d, got %zu numbers\n",
                   model_path.c_str(), model->nq, q.size());
      return kExitInvalidInput;
    }
    for (int i = 0; i < model->nq; ++i) {
      if (!std::isfinite(q[i])) {
        std::fprintf(stderr, "armenv render: --q: value %d is not finite\n", i + 1);
        return kExitInvalidInput;
      }
      data->qpos[i] = q[i];
    }
    // a pose outside a joint's range still renders, with a warning naming the joint
    for (int j = 0; j < model->njnt; ++j) {
      const int adr = model->jnt_qposadr[j];
      const int type = model->jnt_type[j];
      if (!model->jnt_limited[j] || (type != mjJNT_HINGE && type != mjJNT_SLIDE)) continue;
      if (q[adr] < model->jnt_range[2 * j] || q[adr] > model->jnt_range[2 * j + 1]) {
        const char* name = mj_id2name(model.get(), mjOBJ_JOINT, j);
        std::fprintf(stderr,
                     "armenv render: warning: joint %s at %s is outside its range [%s, %s]\n",
                     name ? name : std::to_string(j).c_str(), armenv::FormatDouble(q[adr]).c_str(),
                     armenv::FormatDouble(model->jnt_range[2 * j]).c_str(),
                     armenv::FormatDouble(model->jnt_range[2 * j + 1]).c_str());
      }
    }
  }
  mj_forward(model.get(), data.get());

  // render and write
  std::unique_ptr<armenv::render::Renderer> renderer;
  armenv::render::Image image;
  armenv::render::Status status = armenv::render::Renderer::Create(model.get(), options, &renderer);
  if (status.ok()) status = renderer->Render(data.get(), &image);
  if (status.ok()) status = armenv::render::WritePng(image, out_path);
  if (!status.ok()) {
    std::fprintf(stderr, "armenv render: %s\n", status.message().c_str());
    return kExitInvalidInput;
  }
  std::printf("wrote %s (%dx%d)\n", out_path.c_str(), image.width, image.height);
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("render", "render a picture of a model at a pose to PNG (offscreen, EGL)",
               RunRender);
