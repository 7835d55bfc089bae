// A small RGB raster and its PNG encoding (libpng), for the top-down storey maps.
#ifndef COVPLAN_CORE_UTIL_IMAGE_H_
#define COVPLAN_CORE_UTIL_IMAGE_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace covplan {

using Rgb = std::array<uint8_t, 3>;

class Image {
 public:
  Image(int width, int height, Rgb fill = {255, 255, 255})
      : width_(width), height_(height), pixels_(static_cast<size_t>(width) * height, fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  void Set(int x, int y, Rgb c) {
    if (x >= 0 && y >= 0 && x < width_ && y < height_)
      pixels_[static_cast<size_t>(y) * width_ + x] = c;
  }
  Rgb Get(int x, int y) const { return pixels_[static_cast<size_t>(y) * width_ + x]; }
  void FillRect(int x0, int y0, int x1, int y1, Rgb c);

  absl::Status WritePng(const std::string& path) const;
  std::string EncodePng() const;

 private:
  int width_, height_;
  std::vector<Rgb> pixels_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_IMAGE_H_
