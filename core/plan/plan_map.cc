#include "core/plan/plan_map.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/plan/coverage_report.h"
#include "core/plan/plan_export.h"

namespace covplan {
namespace {

constexpr Rgb kRoute = {30, 80, 230};
constexpr Rgb kViewpoint = {230, 120, 0};
constexpr Rgb kUncovered = {220, 20, 20};  // seen by a candidate, but not covered
constexpr Rgb kUnseen = {240, 170, 170};   // seen by no candidate at all
constexpr Rgb kText = {0, 0, 0};

// 3 x 5 pixel digits, one row per byte (bits 2..0 = columns left to right).
constexpr uint8_t kDigits[10][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}};

void DrawNumber(Image& img, int x, int y, int number, int scale) {
  const std::string s = std::to_string(number);
  for (size_t k = 0; k < s.size(); ++k) {
    const auto& glyph = kDigits[s[k] - '0'];
    for (int row = 0; row < 5; ++row) {
      for (int col = 0; col < 3; ++col) {
        if (glyph[row] >> (2 - col) & 1) {
          const int px = x + static_cast<int>(k) * 4 * scale + col * scale, py = y + row * scale;
          img.FillRect(px, py, px + scale - 1, py + scale - 1, kText);
        }
      }
    }
  }
}

void DrawLine(Image& img, int x0, int y0, int x1, int y1, Rgb c) {  // Bresenham
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    img.FillRect(x0, y0, x0 + 1, y0 + 1, c);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

}  // namespace

Image RenderPlanMap(const ModelBundle& bundle, int storey, const PlanResult& plan,
                    const std::vector<char>& seen) {
  MapFrame f;
  Image img = RenderStoreyMap(bundle, storey, 0, &f);
  const auto& sel = plan.viewpoints.selection;
  // Unseen first, so a real gap (red) is never hidden under one. Targets below the floor or
  // facing down (slab undersides, the bottoms of boxes standing on the floor) would paint over
  // the whole storey and are left out.
  const double floor_z = bundle.storeys[storey].height_m - 0.05;
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t t = 0; t < bundle.targets.size(); ++t) {
      const TargetPoint& p = bundle.targets[t];
      if (sel.covered_mask[t] || p.storey != storey || p.position.z() < floor_z ||
          p.normal.z() < -0.5f) {
        continue;
      }
      if (pass == static_cast<int>(seen[t])) {
        img.Set(f.ToPixelX(p.position.x()), f.ToPixelY(p.position.y()),
                seen[t] ? kUncovered : kUnseen);
      }
    }
  }
  const auto& pts = plan.route.points;
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const bool here = StoreyOf(bundle.storeys, pts[i].z()) == storey ||
                      StoreyOf(bundle.storeys, pts[i + 1].z()) == storey;
    if (!here) continue;
    DrawLine(img, f.ToPixelX(pts[i].x()), f.ToPixelY(pts[i].y()), f.ToPixelX(pts[i + 1].x()),
             f.ToPixelY(pts[i + 1].y()), kRoute);
  }
  const int r = std::max(2, static_cast<int>(0.15 / f.pixel_m));
  const int scale = std::max(1, static_cast<int>(0.06 / f.pixel_m));
  const Eigen::Vector3d offset = OriginOffset(bundle);  // the plan is in the model frame
  for (int k = 0; k < plan.plan.viewpoints_size(); ++k) {
    const auto& b = plan.plan.viewpoints(k).base_position();
    if (plan.plan.viewpoints(k).storey() != storey) continue;
    const int x = f.ToPixelX(b.x() - offset.x()), y = f.ToPixelY(b.y() - offset.y());
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (dx * dx + dy * dy <= r * r) img.Set(x + dx, y + dy, kViewpoint);
      }
    }
    DrawNumber(img, x + r + 1, y - r - 2, k + 1, scale);
  }
  if (storey == StoreyOf(bundle.storeys, pts.empty() ? 0 : pts[0].z()) && !pts.empty()) {
    const int x = f.ToPixelX(pts[0].x()), y = f.ToPixelY(pts[0].y());
    img.FillRect(x - r, y - r, x + r, y + r, kRoute);  // the start: a blue square
  }
  return img;
}

std::vector<std::pair<std::string, std::string>> PlanFiles(const ModelBundle& bundle,
                                                           const PlanResult& plan, bool with_png) {
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("plan.json", PlanToJson(plan.plan));
  files.emplace_back("route.ply", EncodeRoutePly(plan.plan));
  std::vector<Eigen::Vector3f> uncovered;
  std::vector<std::array<uint8_t, 3>> colours;
  for (size_t t = 0; t < bundle.targets.size(); ++t) {
    if (plan.viewpoints.selection.covered_mask[t]) continue;
    uncovered.push_back(
        (bundle.targets[t].position.cast<double>() + OriginOffset(bundle)).cast<float>());
    colours.push_back({230, 20, 20});
  }
  files.emplace_back("uncovered.ply", EncodePointsPly(uncovered, colours));
  // Per element: what a BIM platform colours its model by.
  v1::CoverageReport elements;
  *elements.mutable_elements() = plan.plan.coverage().elements();
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(elements, &json, options);
  files.emplace_back("elements.json", json + "\n");
  files.emplace_back("elements.csv", ElementCoverageCsv(plan.plan.coverage()));
  if (with_png) {
    const std::vector<char> seen = plan.viewpoints.rewards.visible.Seen(bundle.targets.size());
    for (size_t i = 0; i < bundle.storeys.size(); ++i) {
      files.emplace_back("plan_storey_" + std::to_string(i) + ".png",
                         RenderPlanMap(bundle, static_cast<int>(i), plan, seen).EncodePng());
    }
  }
  return files;
}

}  // namespace covplan
