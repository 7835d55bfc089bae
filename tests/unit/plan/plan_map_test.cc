// The storey maps: readable at 50 px per metre, a legend and a title with text in it, floor the
// robot cannot reach in its own colour, every stop drawn and no label on another.
#include "core/plan/plan_map.h"

#include <gtest/gtest.h>

#include <set>

#include "core/plan/internal/label_placement.h"
#include "tests/support/test_meshes.h"
#include "tests/unit/plan/artificial_plan.h"

namespace covplan {
namespace {

int CountPixels(const Canvas& c, int x0, int y0, int x1, int y1, auto&& pred) {
  int n = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) n += pred(c.Get(x, y)) ? 1 : 0;
  }
  return n;
}

bool Dark(Rgb p) { return p[0] < 80 && p[1] < 80 && p[2] < 80; }

TEST(PlanMap, TheArtificialBuildingsMapReadsWithoutTheDocs) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  const PlanResult* plan = &testing_util::ArtificialPlan();
  ASSERT_GT(plan->plan.viewpoints_size(), 0);
  const std::vector<char> seen = plan->viewpoints.rewards.visible.Seen(bundle.targets.size());
  PlanMapLayout L;
  const auto canvas = RenderPlanMap(bundle, 0, *plan, seen, &L);
  const Canvas& c = *canvas;
  EXPECT_DOUBLE_EQ(L.pixel_m, 0.02) << "50 px per metre for a 17 m building";
  const auto& bbox = bundle.manifest.stats().bbox();
  EXPECT_GE(L.map_w, (bbox.max().x() - bbox.min().x()) / 0.02);
  EXPECT_EQ(L.stops, plan->plan.viewpoints_size()) << "one storey: every stop on it";
  EXPECT_EQ(L.label_overlaps, 0);
  // Text in the title band and in the legend (a font was found and drawn).
  EXPECT_GT(CountPixels(c, 0, 0, c.width(), L.map_y - 10, Dark), 500);
  EXPECT_GT(CountPixels(c, L.legend_x, L.legend_y, L.legend_x + L.legend_w, L.legend_y + L.legend_h,
                        Dark),
            1000);
  // The floor the robot reaches in green, the cut-off part in tan (the building has one).
  const int green = CountPixels(c, L.map_x, L.map_y, L.map_x + L.map_w, L.map_y + L.map_h,
                                [](Rgb p) { return p == kReachableFloor; });
  const int tan = CountPixels(c, L.map_x, L.map_y, L.map_x + L.map_w, L.map_y + L.map_h,
                              [](Rgb p) { return p == kUnreachableFloor; });
  EXPECT_GT(green, 100000);
  ASSERT_FALSE(plan->viewpoints.unreachable.empty());
  EXPECT_GT(tan, 1000);
  EXPECT_TRUE(c.ok()) << "every drawing call succeeded";
  const std::string png = c.EncodePng();
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

// Stops in a dense cluster: every label finds a place of its own, off every marker.
TEST(LabelPlacement, DenseStopsGetLabelsThatOverlapNothing) {
  std::vector<internal::LabelRequest> labels;
  for (int i = 0; i < 60; ++i) {
    labels.push_back({200.0 + 18 * (i % 8), 200.0 + 18 * (i / 8), 22, 16});
  }
  const double r = 7;
  const auto placed = internal::PlaceLabels(labels, r, {0, 0, 600, 600});
  ASSERT_EQ(placed.size(), labels.size());
  for (size_t i = 0; i < placed.size(); ++i) {
    EXPECT_FALSE(placed[i].overlaps) << i;
    for (size_t j = 0; j < i; ++j)
      EXPECT_FALSE(placed[i].box.Overlaps(placed[j].box)) << i << " " << j;
    for (const auto& l : labels) {
      EXPECT_FALSE(placed[i].box.Overlaps({l.anchor_x - r, l.anchor_y - r, 2 * r, 2 * r}));
    }
  }
  EXPECT_FALSE(placed[0].leader) << "the first label sits next to its stop";
  // With no room at all, a label says it overlaps rather than vanish.
  const auto cramped = internal::PlaceLabels(labels, r, {190, 190, 150, 150});
  int overlapping = 0;
  for (const auto& p : cramped) overlapping += p.overlaps ? 1 : 0;
  EXPECT_GT(overlapping, 0);
}

}  // namespace
}  // namespace covplan
