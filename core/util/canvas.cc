#include "core/util/canvas.h"

#include <cairo.h>

#include <cstring>

#include "core/util/utf8.h"

namespace covplan {
namespace {

void SetColour(cairo_t* cr, Rgb c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0, alpha);
}

void SelectFont(cairo_t* cr, double size_px, bool bold) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
}

// Fills the current path, then strokes it when outline_px > 0.
void FillAndOutline(cairo_t* cr, Rgb fill, Rgb outline, double outline_px) {
  SetColour(cr, fill);
  if (outline_px <= 0) {
    cairo_fill(cr);
    return;
  }
  cairo_fill_preserve(cr);
  SetColour(cr, outline);
  cairo_set_line_width(cr, outline_px);
  cairo_stroke(cr);
}

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

struct Canvas::Impl {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
};

Canvas::Canvas(int width, int height, Rgb background)
    : width_(width), height_(height), impl_(std::make_unique<Impl>()) {
  impl_->surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  impl_->cr = cairo_create(impl_->surface);
  SetColour(impl_->cr, background);
  cairo_paint(impl_->cr);
}

Canvas::~Canvas() {
  cairo_destroy(impl_->cr);
  cairo_surface_destroy(impl_->surface);
}

void Canvas::DrawImage(const Image& image, int x0, int y0) {
  cairo_surface_flush(impl_->surface);
  unsigned char* data = cairo_image_surface_get_data(impl_->surface);
  const int stride = cairo_image_surface_get_stride(impl_->surface);
  if (data == nullptr) return;
  for (int y = 0; y < image.height(); ++y) {
    const int cy = y0 + y;
    if (cy < 0 || cy >= height_) continue;
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(cy) * stride);
    for (int x = 0; x < image.width(); ++x) {
      const int cx = x0 + x;
      if (cx < 0 || cx >= width_) continue;
      const Rgb c = image.Get(x, y);
      row[cx] = (uint32_t{c[0]} << 16) | (uint32_t{c[1]} << 8) | c[2];  // CAIRO_FORMAT_RGB24
    }
  }
  cairo_surface_mark_dirty(impl_->surface);
}

void Canvas::FillRect(double x, double y, double w, double h, Rgb c, double alpha) {
  cairo_t* cr = impl_->cr;
  SetColour(cr, c, alpha);
  cairo_rectangle(cr, x, y, w, h);
  cairo_fill(cr);
}

void Canvas::StrokeRect(double x, double y, double w, double h, Rgb c, double line_px) {
  cairo_t* cr = impl_->cr;
  SetColour(cr, c);
  cairo_set_line_width(cr, line_px);
  cairo_rectangle(cr, x, y, w, h);
  cairo_stroke(cr);
}

void Canvas::Polyline(const std::vector<Point>& points, Rgb c, double line_px, double alpha) {
  if (points.size() < 2) return;
  cairo_t* cr = impl_->cr;
  SetColour(cr, c, alpha);
  cairo_set_line_width(cr, line_px);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_move_to(cr, points[0].first, points[0].second);
  for (size_t i = 1; i < points.size(); ++i) cairo_line_to(cr, points[i].first, points[i].second);
  cairo_stroke(cr);
}

void Canvas::FillPolygon(const std::vector<Point>& points, Rgb fill, Rgb outline,
                         double outline_px) {
  if (points.size() < 3) return;
  cairo_t* cr = impl_->cr;
  cairo_move_to(cr, points[0].first, points[0].second);
  for (size_t i = 1; i < points.size(); ++i) cairo_line_to(cr, points[i].first, points[i].second);
  cairo_close_path(cr);
  FillAndOutline(cr, fill, outline, outline_px);
}

void Canvas::FillCircle(double x, double y, double radius, Rgb fill, Rgb outline,
                        double outline_px) {
  cairo_t* cr = impl_->cr;
  cairo_new_sub_path(cr);
  cairo_arc(cr, x, y, radius, 0, 6.283185307179586);
  FillAndOutline(cr, fill, outline, outline_px);
}

Canvas::TextExtent Canvas::MeasureText(const std::string& utf8, double size_px, bool bold) const {
  cairo_t* cr = impl_->cr;
  SelectFont(cr, size_px, bold);
  cairo_text_extents_t te;
  cairo_text_extents(cr, ToValidUtf8(utf8).c_str(), &te);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  return {te.x_advance, fe.ascent, fe.descent};
}

void Canvas::Text(double x, double y, const std::string& utf8, double size_px, Rgb c, bool bold) {
  cairo_t* cr = impl_->cr;
  SelectFont(cr, size_px, bold);
  SetColour(cr, c);
  cairo_move_to(cr, x, y);
  // cairo stops drawing for good on malformed UTF-8: text from a model is made valid first.
  cairo_show_text(cr, ToValidUtf8(utf8).c_str());
  cairo_new_path(cr);
}

Rgb Canvas::Get(int x, int y) const {
  cairo_surface_flush(impl_->surface);
  const unsigned char* data = cairo_image_surface_get_data(impl_->surface);
  const int stride = cairo_image_surface_get_stride(impl_->surface);
  if (data == nullptr || x < 0 || y < 0 || x >= width_ || y >= height_) return {0, 0, 0};
  uint32_t v;
  std::memcpy(&v, data + static_cast<size_t>(y) * stride + 4 * static_cast<size_t>(x), 4);
  return {static_cast<uint8_t>(v >> 16), static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v)};
}

bool Canvas::ok() const {
  return cairo_surface_status(impl_->surface) == CAIRO_STATUS_SUCCESS &&
         cairo_status(impl_->cr) == CAIRO_STATUS_SUCCESS;
}

std::string Canvas::EncodePng() const {
  cairo_surface_flush(impl_->surface);
  std::string out;
  if (cairo_surface_write_to_png_stream(impl_->surface, AppendToString, &out) !=
      CAIRO_STATUS_SUCCESS) {
    return {};
  }
  return out;
}

}  // namespace covplan
