// Canvas: a 2-D drawing surface for the maps people read (cairo: antialiased lines, filled
// shapes, text in DejaVu Sans), encoded as PNG. Pixel coordinates, origin top-left, y down.
//
// Text needs a font that fontconfig finds ("DejaVu Sans": Debian's fonts-dejavu-core, which
// scripts/install-deps.sh and the container image install).
//
// Not thread-safe; one canvas per thread.
#ifndef COVPLAN_CORE_UTIL_CANVAS_H_
#define COVPLAN_CORE_UTIL_CANVAS_H_

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/util/image.h"

namespace covplan {

class Canvas {
 public:
  using Point = std::pair<double, double>;
  struct TextExtent {
    double width = 0;    // advance of the whole string
    double ascent = 0;   // above the baseline
    double descent = 0;  // below it
  };

  Canvas(int width, int height, Rgb background = {255, 255, 255});
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }

  // The image's pixels, unscaled, with its top-left pixel at (x, y).
  void DrawImage(const Image& image, int x, int y);
  void FillRect(double x, double y, double w, double h, Rgb c, double alpha = 1.0);
  void StrokeRect(double x, double y, double w, double h, Rgb c, double line_px);
  void Polyline(const std::vector<Point>& points, Rgb c, double line_px, double alpha = 1.0);
  void FillPolygon(const std::vector<Point>& points, Rgb fill, Rgb outline, double outline_px);
  void FillCircle(double x, double y, double radius, Rgb fill, Rgb outline, double outline_px);

  TextExtent MeasureText(const std::string& utf8, double size_px, bool bold = false) const;
  // Text with its baseline's left end at (x, y).
  void Text(double x, double y, const std::string& utf8, double size_px, Rgb c, bool bold = false);

  // The pixel at (x, y) (for tests); black outside the canvas.
  Rgb Get(int x, int y) const;
  // False when cairo could not make the surface (over 32,767 pixels a side) or a drawing failed.
  bool ok() const;
  // Empty when the surface could not be encoded.
  std::string EncodePng() const;

 private:
  struct Impl;
  int width_, height_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_CANVAS_H_
