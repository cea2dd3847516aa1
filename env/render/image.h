// An RGB image in memory and its PNG encoding (libpng's simplified API).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "env/render/status.h"

namespace armenv::render {

// 8-bit RGB, row-major, row 0 at the top (the order PNG and video encoders expect).
struct Image {
  int width = 0;             // pixels
  int height = 0;            // pixels
  std::vector<uint8_t> rgb;  // pixel bytes (height x width x 3)

  // pointer to pixel (x, y), x to the right, y down from the top row
  const uint8_t* At(int x, int y) const { return rgb.data() + (3 * (y * width + x)); }
};

// (image, path) => PNG file at `path`. Errors name the file and libpng's reason.
Status WritePng(const Image& image, const std::string& path);

// (image) => PNG bytes in `png`
Status EncodePng(const Image& image, std::vector<uint8_t>* png);

// (path) => image (converted to 8-bit RGB whatever the file's format)
Status ReadPng(const std::string& path, Image* image);

}  // namespace armenv::render
