// <armenv/render.h>, the one public header of armenv::render: headless rendering, videos and the
// camera over a model's states. Code inside armenv includes the headers below directly;
// docs/install.md "Installing and linking armenv" lists every library and its header.
#pragma once

#include "env/render/camera.h"
#include "env/render/framing.h"
#include "env/render/image.h"
#include "env/render/recorder.h"
#include "env/render/renderer.h"
#include "env/render/status.h"
#include "env/render/video.h"
