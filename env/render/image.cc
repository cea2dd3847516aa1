#include "env/render/image.h"

#include <png.h>

#include <cerrno>
#include <cstring>

namespace armenv::render {

namespace {

// (image) => error text when the buffer does not match its size, else ""
std::string CheckImage(const Image& image) {
  if (image.width <= 0 || image.height <= 0) {
    return "image has no pixels (" + std::to_string(image.width) + "x" +
           std::to_string(image.height) + ")";
  }
  const size_t expected = static_cast<size_t>(image.width) * image.height * 3;
  if (image.rgb.size() != expected) {
    return "image buffer holds " + std::to_string(image.rgb.size()) + " bytes, expected " +
           std::to_string(expected);
  }
  return "";
}

// (image) => libpng's description of it
png_image Describe(const Image& image) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  return png;
}

}  // namespace

Status WritePng(const Image& image, const std::string& path) {
  if (std::string bad = CheckImage(image); !bad.empty()) return Status::Error(path + ": " + bad);
  png_image png = Describe(image);
  const int ok = png_image_write_to_file(&png, path.c_str(), 0, image.rgb.data(), 0, nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  if (!ok) {
    return Status::Error(
        path + ": cannot write PNG: " + (message.empty() ? std::strerror(errno) : message));
  }
  return Status::Ok();
}

Status EncodePng(const Image& image, std::vector<uint8_t>* out) {
  if (std::string bad = CheckImage(image); !bad.empty()) return Status::Error(bad);
  // first call sizes the buffer, second call fills it
  png_image png = Describe(image);
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgb.data(), 0, nullptr)) {
    return Status::Error(std::string("cannot encode PNG: ") + png.message);
  }
  out->resize(size);
  if (!png_image_write_to_memory(&png, out->data(), &size, 0, image.rgb.data(), 0, nullptr)) {
    return Status::Error(std::string("cannot encode PNG: ") + png.message);
  }
  out->resize(size);
  return Status::Ok();
}

Status ReadPng(const std::string& path, Image* image) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) {
    return Status::Error(path + ": cannot read PNG: " + png.message);
  }
  png.format = PNG_FORMAT_RGB;
  image->width = static_cast<int>(png.width);
  image->height = static_cast<int>(png.height);
  image->rgb.assign(PNG_IMAGE_SIZE(png), 0);
  if (!png_image_finish_read(&png, nullptr, image->rgb.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    return Status::Error(path + ": cannot decode PNG: " + message);
  }
  return Status::Ok();
}

}  // namespace armenv::render
