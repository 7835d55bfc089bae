#include "core/plan/plan_map.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "core/plan/coverage_report.h"
#include "core/plan/geo_export.h"
#include "core/plan/internal/label_placement.h"
#include "core/plan/plan_export.h"
#include "core/plan/plan_palette.h"
#include "core/plan/plan_scene.h"
#include "core/plan/robot_exports.h"
#include "core/util/utf8.h"

namespace covplan {
namespace {

constexpr double kPixelsPerMetre = 50;
constexpr double kCellM = 0.2;  // uncovered targets are drawn per cell of this size

// 1, 2 or 5 times a power of ten: the smallest such step of at least min_m.
double NiceStep(double min_m) {
  const double p = std::pow(10.0, std::floor(std::log10(std::max(min_m, 1e-3))));
  for (double f : {1.0, 2.0, 5.0, 10.0}) {
    if (f * p >= min_m) return f * p;
  }
  return 10 * p;
}

std::string Thousands(uint64_t n) {
  std::string digits = std::to_string(n), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

std::string Metres(double v) {
  if (std::abs(v) < 1e-9) v = 0;  // no "-0 m"
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(v - std::round(v)) < 1e-6 ? "%.0f m" : "%.1f m", v);
  return buf;
}

// `text` in lines of at most max_bytes, broken at spaces (a longer word is cut on a character
// boundary), at most max_lines of them, the last ending in "..." when text was left over.
std::vector<std::string> Wrap(const std::string& text, size_t max_bytes, size_t max_lines) {
  std::vector<std::string> lines;
  std::string line;
  bool cut = false;
  for (absl::string_view word : absl::StrSplit(ToValidUtf8(text), ' ', absl::SkipEmpty())) {
    std::string w = ToValidUtf8(std::string_view(word.data(), word.size()), max_bytes);
    if (!line.empty() && line.size() + 1 + w.size() > max_bytes) {
      if (lines.size() + 1 == max_lines) {
        cut = true;
        break;
      }
      lines.push_back(std::move(line));
      line.clear();
    }
    line += (line.empty() ? "" : " ") + w;
  }
  if (!line.empty()) lines.push_back(std::move(line) + (cut ? " ..." : ""));
  return lines;
}

void Triangle(Canvas& c, double x, double y, double r, bool up) {
  const double s = up ? -1 : 1;
  c.FillPolygon({{x, y + s * r}, {x - r, y - s * r * 0.8}, {x + r, y - s * r * 0.8}}, kStoreyChange,
                kWhite, 1.5);
}

}  // namespace

std::unique_ptr<Canvas> RenderPlanMap(const ModelBundle& bundle, int storey, const PlanResult& plan,
                                      const std::vector<char>& seen, PlanMapLayout* layout_out) {
  const double pixel_m = StoreyMapPixelM(bundle, 1.0 / kPixelsPerMetre);
  MapFrame f;
  const Image floor = RenderStoreyMap(bundle, storey, pixel_m, &f, &plan.viewpoints.reachable);

  // Canvas: title band, the map with its axes on the left and below, the legend on the right.
  PlanMapLayout L;
  L.pixel_m = pixel_m;
  // The largest part of this storey's floor the robot cannot reach, and why (coverage report).
  const v1::UnreachablePart* cut_off = nullptr;
  for (const auto& part : plan.plan.coverage().unreachable_parts()) {
    if (part.storey() == storey &&
        (cut_off == nullptr || part.walkable_area_m2() > cut_off->walkable_area_m2())) {
      cut_off = &part;
    }
  }
  const std::vector<std::string> why =
      cut_off == nullptr ? std::vector<std::string>{}
                         : Wrap(absl::StrFormat("Not reached: %.0f m\xc2\xb2 of floor (tan): %s",
                                                cut_off->walkable_area_m2(), cut_off->reason()),
                                120, 3);
  L.map_x = 78;
  L.map_y = 104 + 20 * static_cast<int>(why.size());
  L.map_w = floor.width();
  L.map_h = floor.height();
  L.legend_w = 380;
  L.legend_x = L.map_x + L.map_w + 28;
  L.legend_y = L.map_y;
  L.legend_h = 586;
  const int width = std::max(L.legend_x + L.legend_w + 16, 1000);
  const int height = std::max(L.map_y + L.map_h + 60, L.legend_y + L.legend_h + 16);
  auto canvas = std::make_unique<Canvas>(width, height);
  Canvas& c = *canvas;
  c.DrawImage(floor, L.map_x, L.map_y);
  c.StrokeRect(L.map_x - 0.5, L.map_y - 0.5, L.map_w + 1, L.map_h + 1, kMuted, 1);
  auto mx = [&](double x) { return L.map_x + (x - f.min_x) / pixel_m; };
  auto my = [&](double y) { return L.map_y + (f.max_y - y) / pixel_m; };
  const Eigen::Vector3d offset = OriginOffset(bundle);  // the plan is in the model frame

  // What is left uncovered, per 0.2 m cell: red wins over pink. Targets below the floor or
  // facing down (slab undersides, the bottoms of boxes standing on the floor) would paint over
  // the whole storey and are left out.
  const auto& sel = plan.viewpoints.selection;
  const double floor_z = bundle.storeys[storey].height_m - 0.05;
  std::unordered_map<int64_t, char> cells;  // key → 1 unseen, 2 uncovered but seen
  for (size_t t = 0; t < bundle.targets.size(); ++t) {
    const TargetPoint& p = bundle.targets[t];
    if (sel.covered_mask[t] || p.storey != storey || p.position.z() < floor_z ||
        p.normal.z() < -0.5f) {
      continue;
    }
    // The tops of walls and cabinets, above any ground sensor, are unseen by design; drawn,
    // they would hide the walls.
    if (!seen[t] && p.normal.z() > 0.5f && p.position.z() > floor_z + 1.6) continue;
    const int64_t cx = static_cast<int64_t>(std::floor((p.position.x() - f.min_x) / kCellM));
    const int64_t cy = static_cast<int64_t>(std::floor((f.max_y - p.position.y()) / kCellM));
    char& state = cells[cx * 1000003 + cy];
    state = std::max<char>(state, seen[t] ? 2 : 1);
  }
  const double cell_px = kCellM / pixel_m;
  for (const auto& [key, state] : cells) {
    const int64_t cx = key / 1000003, cy = key % 1000003;
    if (state == 2) {
      c.FillRect(L.map_x + cx * cell_px, L.map_y + cy * cell_px, cell_px, cell_px, kUncovered,
                 0.85);
    } else {  // a dot pattern: the floor's colour (reachable or not) shows between the dots
      c.FillRect(L.map_x + (cx + 0.25) * cell_px, L.map_y + (cy + 0.25) * cell_px, cell_px / 2,
                 cell_px / 2, kUnseenDot);
    }
  }

  // The route on this storey, and where it changes storey.
  const auto& pts = plan.route.points;
  double route_here_m = 0;
  std::vector<Canvas::Point> run;
  auto flush = [&] {
    c.Polyline(run, kRoute, 3, 0.9);
    run.clear();
  };
  std::vector<std::pair<Canvas::Point, bool>> changes;  // position, up
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const int a = StoreyOf(bundle.storeys, pts[i].z()),
              b = StoreyOf(bundle.storeys, pts[i + 1].z());
    if (a != storey && b != storey) {
      flush();
      continue;
    }
    if (run.empty()) run.emplace_back(mx(pts[i].x()), my(pts[i].y()));
    run.emplace_back(mx(pts[i + 1].x()), my(pts[i + 1].y()));
    if (a == storey && b == storey) route_here_m += (pts[i + 1] - pts[i]).norm();
    if (a != b) {
      const auto& here = a == storey ? pts[i] : pts[i + 1];
      changes.push_back({{mx(here.x()), my(here.y())}, (a == storey ? b : a) > storey});
    }
  }
  flush();
  const double marker_r = std::max(7.0, 0.15 / pixel_m);
  for (const auto& [at, up] : changes) Triangle(c, at.first, at.second, marker_r + 2, up);

  // The start and the stops, then their labels.
  std::vector<internal::LabelRequest> requests;
  std::vector<std::string> texts;
  const double label_px = 13;
  auto add_label = [&](double x, double y, const std::string& text) {
    const Canvas::TextExtent e = c.MeasureText(text, label_px, true);
    requests.push_back({x, y, e.width + 6, e.ascent + e.descent + 2});
    texts.push_back(text);
  };
  const bool start_here = !pts.empty() && StoreyOf(bundle.storeys, pts[0].z()) == storey;
  if (start_here) {
    const double x = mx(pts[0].x()), y = my(pts[0].y());
    c.FillRect(x - marker_r, y - marker_r, 2 * marker_r, 2 * marker_r, kRoute);
    c.StrokeRect(x - marker_r, y - marker_r, 2 * marker_r, 2 * marker_r, kWhite, 1.5);
    add_label(x, y, "start");
  }
  for (int k = 0; k < plan.plan.viewpoints_size(); ++k) {
    if (plan.plan.viewpoints(k).storey() != storey) continue;
    const auto& b = plan.plan.viewpoints(k).base_position();
    const double x = mx(b.x() - offset.x()), y = my(b.y() - offset.y());
    c.FillCircle(x, y, marker_r, kStop, kText, 1.5);
    add_label(x, y, std::to_string(k + 1));
    ++L.stops;
  }
  const std::vector<internal::PlacedLabel> placed =
      internal::PlaceLabels(requests, marker_r,
                            {static_cast<double>(L.map_x), static_cast<double>(L.map_y),
                             static_cast<double>(L.map_w), static_cast<double>(L.map_h)});
  for (size_t i = 0; i < placed.size(); ++i) {
    const internal::Box& b = placed[i].box;
    if (placed[i].leader) {
      c.Polyline({{requests[i].anchor_x, requests[i].anchor_y}, {b.x + b.w / 2, b.y + b.h / 2}},
                 kMuted, 1);
    }
    c.FillRect(b.x, b.y, b.w, b.h, kWhite, 0.92);
    c.StrokeRect(b.x, b.y, b.w, b.h, kMuted, 0.8);
    c.Text(b.x + 3, b.y + b.h - 4, texts[i], label_px, kText, true);
    L.label_overlaps += placed[i].overlaps ? 1 : 0;
  }

  // Axes: ticks and metres of the plan's frame along the left and bottom edges.
  const double step_m = NiceStep(90 * pixel_m);
  const double x0 = f.min_x, x1 = f.min_x + L.map_w * pixel_m;
  for (double v = std::ceil((x0 + offset.x()) / step_m) * step_m; v - offset.x() <= x1;
       v += step_m) {
    const double px = mx(v - offset.x());
    c.Polyline({{px, L.map_y + L.map_h + 0.5}, {px, L.map_y + L.map_h + 6.0}}, kMuted, 1);
    const std::string t = Metres(v);
    c.Text(px - c.MeasureText(t, 12).width / 2, L.map_y + L.map_h + 20, t, 12, kMuted);
  }
  const double y1 = f.max_y, y0 = f.max_y - L.map_h * pixel_m;
  for (double v = std::ceil((y0 + offset.y()) / step_m) * step_m; v - offset.y() <= y1;
       v += step_m) {
    const double py = my(v - offset.y());
    c.Polyline({{L.map_x - 6.0, py}, {L.map_x - 0.5, py}}, kMuted, 1);
    const std::string t = Metres(v);
    c.Text(L.map_x - 9 - c.MeasureText(t, 12).width, py + 4, t, 12, kMuted);
  }
  c.Text(L.map_x + L.map_w / 2.0 - 10, L.map_y + L.map_h + 40, "x", 13, kMuted, true);
  c.Text(12, L.map_y + L.map_h / 2.0, "y", 13, kMuted, true);

  // Title and the storey's figures.
  const StoreyLevel& level = bundle.storeys[storey];
  std::string model = bundle.manifest.source_file();
  if (const size_t slash = model.find_last_of('/'); slash != std::string::npos) {
    model = model.substr(slash + 1);
  }
  c.Text(16, 30,
         absl::StrFormat("%s  \xe2\x80\x94  %s, floor at %.2f m", model, level.name,
                         level.height_m + offset.z()),
         20, kText, true);
  const v1::StoreyCoverage* cov = nullptr;
  for (const auto& s : plan.plan.coverage().storeys()) {
    if (s.index() == storey) cov = &s;
  }
  if (cov != nullptr) {
    const double observable = cov->observable_count();
    c.Text(16, 56,
           absl::StrFormat(
               "Covered: %.1f %% of the surface the robot can observe here (%s of %s points); "
               "%.1f %% of all %s",
               observable > 0 ? 100.0 * cov->covered_count() / observable : 0.0,
               Thousands(cov->covered_count()), Thousands(cov->observable_count()),
               cov->target_count() > 0 ? 100.0 * cov->covered_count() / cov->target_count() : 0.0,
               Thousands(cov->target_count())),
           15, kText);
    // Which selection the stops come from: mip's bound, or the paper's greedy.
    const v1::PlanMetrics& m = plan.plan.metrics();
    const std::string selection =
        plan.plan.request().selector() != "mip" ? plan.plan.request().selector()
        : m.viewpoint_count_optimal()
            ? "mip, the fewest possible"
            : absl::StrFormat("mip, at least %u", m.viewpoint_lower_bound());
    c.Text(16, 80,
           absl::StrFormat("%d of %d stops (%s), %.1f m of route; walkable floor %.0f m\xc2\xb2, "
                           "reachable from the start %.0f m\xc2\xb2",
                           L.stops, plan.plan.viewpoints_size(), selection, route_here_m,
                           cov->walkable_area_m2(), cov->reachable_area_m2()),
           15, kText);
  }
  for (size_t i = 0; i < why.size(); ++i) {
    c.Text(16, 104 + 20 * static_cast<double>(i), why[i], 14, kUncovered);
  }

  // Legend.
  const double lx = L.legend_x, ly = L.legend_y;
  c.StrokeRect(lx, ly, L.legend_w, L.legend_h, kMuted, 1);
  c.Text(lx + 14, ly + 26, "Legend", 16, kText, true);
  double row = ly + 54;
  auto entry = [&](const std::string& text, const auto& swatch) {
    swatch(lx + 26, row - 5);
    c.Text(lx + 50, row, text, 13, kText);
    row += 26;
  };
  auto square = [&](Rgb colour, double alpha) {
    return [&c, colour, alpha](double x, double y) {
      c.FillRect(x - 9, y - 7, 18, 14, colour, alpha);
      c.StrokeRect(x - 9, y - 7, 18, 14, kMuted, 0.6);
    };
  };
  entry("floor the robot reaches", square(kReachableFloor, 1));
  entry("floor it cannot reach from the start", square(kUnreachableFloor, 1));
  entry("too near a wall for the robot, or no floor", square(kWhite, 1));
  entry(
      "walls, obstacles 0.3\xe2\x80\x93"
      "1.6 m above the floor",
      square(kObstacle, 1));
  entry("not covered; seen from a candidate stop", square(kUncovered, 0.85));
  entry("not covered; seen from no candidate stop", [&](double x, double y) {
    c.StrokeRect(x - 9, y - 7, 18, 14, kMuted, 0.6);
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) c.FillRect(x - 7 + 9 * i, y - 5 + 7 * j, 4, 4, kUnseenDot);
    }
  });
  entry("route", [&](double x, double y) { c.Polyline({{x - 12, y}, {x + 12, y}}, kRoute, 3); });
  entry("stop, numbered in visiting order",
        [&](double x, double y) { c.FillCircle(x, y, 7, kStop, kText, 1.5); });
  entry("start", [&](double x, double y) { c.FillRect(x - 7, y - 7, 14, 14, kRoute); });
  entry("route goes up to another storey", [&](double x, double y) { Triangle(c, x, y, 8, true); });
  entry("route goes down to another storey",
        [&](double x, double y) { Triangle(c, x, y, 8, false); });
  c.Text(lx + 14, row + 2, "Covered surface is not marked.", 12, kMuted);
  row += 34;
  // Scale bar: the shortest nice length (1, 2 or 5 × 10^k m) of at least 120 px.
  const double bar_m = NiceStep(120 * pixel_m);
  const double bar_px = bar_m / pixel_m;
  c.Text(lx + 14, row, "Scale", 13, kText, true);
  row += 14;
  for (int k = 0; k < 2; ++k) {
    c.FillRect(lx + 20 + k * bar_px / 2, row, bar_px / 2, 8, k == 0 ? kText : kWhite);
  }
  c.StrokeRect(lx + 20, row, bar_px, 8, kText, 1);
  c.Text(lx + 16, row + 24, "0", 12, kText);
  c.Text(lx + 20 + bar_px - 10, row + 24, Metres(bar_m), 12, kText);
  c.Text(lx + 14, row + 44, absl::StrFormat("%.0f px per metre", 1.0 / pixel_m), 12, kMuted);
  row += 64;
  // The +y arrow: the plan frame's axes (north is not in the model).
  const double ax = lx + 30, ay = row + 30;
  c.Polyline({{ax, ay + 22}, {ax, ay - 18}}, kText, 2);
  c.FillPolygon({{ax, ay - 26}, {ax - 6, ay - 14}, {ax + 6, ay - 14}}, kText, kText, 0);
  c.Text(ax + 14, ay - 10, "+y of the plan's frame", 13, kText);
  c.Text(ax + 14, ay + 10, absl::StrFormat("(%s, metres, z up)", plan.plan.frame_id()), 12, kMuted);
  if (layout_out != nullptr) *layout_out = L;
  return canvas;
}

std::vector<std::pair<std::string, std::string>> PlanFiles(const ModelBundle& bundle,
                                                           const PlanResult& plan, bool with_png) {
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("plan.json", PlanToJson(plan.plan));
  files.emplace_back("route.ply", EncodeRoutePly(plan.plan));
  const std::vector<char> seen = plan.viewpoints.rewards.visible.Seen(bundle.targets.size());
  std::vector<Eigen::Vector3f> uncovered;
  std::vector<std::array<uint8_t, 3>> colours;
  for (size_t t = 0; t < bundle.targets.size(); ++t) {
    if (plan.viewpoints.selection.covered_mask[t]) continue;
    uncovered.push_back(
        (bundle.targets[t].position.cast<double>() + OriginOffset(bundle)).cast<float>());
    // The maps' colours: red where a candidate sees it, pink where none does.
    colours.push_back(seen[t] ? kUncovered : kUnseen);
  }
  files.emplace_back("uncovered.ply", EncodePointsPly(uncovered, colours));
  // Per element: what a BIM platform colours its model by. {"elements": [...]} and nothing else
  // (a CoverageReport printed whole would add its other fields as zeros).
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json = "{\"elements\": [";
  for (int i = 0; i < plan.plan.coverage().elements_size(); ++i) {
    std::string one;
    (void)google::protobuf::util::MessageToJsonString(plan.plan.coverage().elements(i), &one,
                                                      options);
    json += (i == 0 ? "\n  " : ",\n  ") + one;
  }
  json += "\n]}\n";
  files.emplace_back("elements.json", json);
  files.emplace_back("elements.csv", ElementCoverageCsv(plan.plan.coverage()));
  for (auto& file : RobotExportFiles(bundle, plan)) files.push_back(std::move(file));
  files.emplace_back("stops.geojson", StopsGeoJson(bundle, plan.plan));
  // The scene within 40 MB, so every file of a plan fits one GetPlanFiles answer (64 MB):
  // fewer covered points first, then none of it (the viewer then says it has no scene).
  constexpr size_t kMaxGlbBytes = 40u << 20;
  for (size_t max_points = kMaxScenePoints; max_points >= kMaxScenePoints / 16; max_points /= 4) {
    auto glb = EncodePlanGlb(bundle, plan, seen, max_points);
    if (!glb.ok() || glb->size() > kMaxGlbBytes) continue;
    files.emplace_back("plan.glb", *std::move(glb));
    break;
  }
  if (with_png) {
    for (size_t i = 0; i < bundle.storeys.size(); ++i) {
      files.emplace_back("plan_storey_" + std::to_string(i) + ".png",
                         RenderPlanMap(bundle, static_cast<int>(i), plan, seen)->EncodePng());
    }
  }
  return files;
}

}  // namespace covplan
