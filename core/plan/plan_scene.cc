#include "core/plan/plan_scene.h"

#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "absl/strings/str_format.h"
#include "core/model/storey_detector.h"
#include "core/plan/plan_export.h"
#include "core/plan/plan_palette.h"
#include "core/plan/robot_exports.h"

namespace covplan {
namespace {

using Points = std::vector<Eigen::Vector3f>;

// Builds a glTF model with one binary buffer (the GLB's BIN chunk).
class SceneWriter {
 public:
  SceneWriter() {
    model_.asset.version = "2.0";
    model_.asset.generator = "covplan";
    model_.buffers.resize(1);
  }

  tinygltf::Model& model() { return model_; }

  // A float VEC3 accessor (with the min and max glTF asks of a POSITION).
  int Positions(const Points& points) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector3f hi = -lo;
    for (const auto& p : points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    tinygltf::Accessor a;
    a.bufferView =
        View(points.data(), points.size() * sizeof(float) * 3, TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = TINYGLTF_TYPE_VEC3;
    a.count = points.size();
    a.minValues = {lo.x(), lo.y(), lo.z()};
    a.maxValues = {hi.x(), hi.y(), hi.z()};
    model_.accessors.push_back(std::move(a));
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  int Indices(const std::vector<uint32_t>& indices) {
    tinygltf::Accessor a;
    a.bufferView = View(indices.data(), indices.size() * sizeof(uint32_t),
                        TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.type = TINYGLTF_TYPE_SCALAR;
    a.count = indices.size();
    model_.accessors.push_back(std::move(a));
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  // A flat colour: not metallic, fully rough, seen from both sides.
  int Material(const std::string& name, Rgb colour) {
    tinygltf::Material m;
    m.name = name;
    m.pbrMetallicRoughness.baseColorFactor = {colour[0] / 255.0, colour[1] / 255.0,
                                              colour[2] / 255.0, 1.0};
    m.pbrMetallicRoughness.metallicFactor = 0;
    m.pbrMetallicRoughness.roughnessFactor = 1;
    m.doubleSided = true;
    model_.materials.push_back(std::move(m));
    return static_cast<int>(model_.materials.size()) - 1;
  }

  // A mesh of one primitive; `indices` < 0 for none.
  int Mesh(const std::string& name, int positions, int indices, int mode, int material) {
    tinygltf::Primitive p;
    p.attributes["POSITION"] = positions;
    p.indices = indices;
    p.mode = mode;
    p.material = material;
    tinygltf::Mesh m;
    m.name = name;
    m.primitives.push_back(std::move(p));
    model_.meshes.push_back(std::move(m));
    return static_cast<int>(model_.meshes.size()) - 1;
  }

  // A node under `parent` (< 0: a root of the scene).
  int Node(const std::string& name, int parent, int mesh = -1) {
    tinygltf::Node n;
    n.name = name;
    n.mesh = mesh;
    model_.nodes.push_back(std::move(n));
    const int index = static_cast<int>(model_.nodes.size()) - 1;
    if (parent >= 0) model_.nodes[parent].children.push_back(index);
    return index;
  }
  tinygltf::Node& node(int i) { return model_.nodes[i]; }

 private:
  int View(const void* data, size_t bytes, int target) {
    auto& buffer = model_.buffers[0].data;
    while (buffer.size() % 4 != 0) buffer.push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = buffer.size();
    v.byteLength = bytes;
    v.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buffer.insert(buffer.end(), p, p + bytes);
    model_.bufferViews.push_back(v);
    return static_cast<int>(model_.bufferViews.size()) - 1;
  }

  tinygltf::Model model_;
};

// A node with a mesh of points, or without a mesh when there are none (glTF accessors need a
// count of at least 1).
int PointsNode(SceneWriter& w, const std::string& name, int parent, const Points& points, int mode,
               int material, const std::vector<uint32_t>* indices = nullptr) {
  if (points.empty()) return w.Node(name, parent);
  const int positions = w.Positions(points);
  const int index = indices != nullptr ? w.Indices(*indices) : -1;
  return w.Node(name, parent, w.Mesh(name, positions, index, mode, material));
}

// The stop marker's parts, in the stop's frame (origin at the robot's base, x along the
// heading, z up): a flat arrow just above the floor, a unit-height post (scaled to the sensor
// height) and an octahedron at the sensor.
void Arrow(Points& p, std::vector<uint32_t>& t) {
  constexpr float z = 0.02f;
  p = {{-0.15f, -0.06f, z}, {0.2f, -0.06f, z}, {0.2f, 0.06f, z}, {-0.15f, 0.06f, z},
       {0.2f, -0.18f, z},   {0.45f, 0.0f, z},  {0.2f, 0.18f, z}};
  t = {0, 1, 2, 0, 2, 3, 4, 5, 6};
}
void Post(Points& p, std::vector<uint32_t>& t) {
  constexpr float r = 0.025f;
  p.clear();
  for (float z : {0.0f, 1.0f}) {
    p.insert(p.end(), {{-r, -r, z}, {r, -r, z}, {r, r, z}, {-r, r, z}});
  }
  t.clear();
  for (uint32_t k = 0; k < 4; ++k) {
    const uint32_t a = k, b = (k + 1) % 4;
    t.insert(t.end(), {a, b, b + 4, a, b + 4, a + 4});
  }
}
void Octahedron(Points& p, std::vector<uint32_t>& t) {
  constexpr float r = 0.12f;
  p = {{r, 0, 0}, {0, r, 0}, {-r, 0, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  t.clear();
  for (uint32_t k = 0; k < 4; ++k) {
    const uint32_t a = k, b = (k + 1) % 4;
    t.insert(t.end(), {a, b, 4, b, a, 5});
  }
}

tinygltf::Value Number(double v) { return tinygltf::Value(v); }
tinygltf::Value Integer(int64_t v) { return tinygltf::Value(static_cast<int>(v)); }
tinygltf::Value Text(const std::string& s) { return tinygltf::Value(s); }

}  // namespace

absl::StatusOr<std::string> EncodePlanGlb(const ModelBundle& bundle, const PlanResult& result,
                                          const std::vector<char>& seen, size_t max_points) {
  const v1::Plan& plan = result.plan;
  const auto& mask = result.viewpoints.selection.covered_mask;
  if (seen.size() != bundle.targets.size() || mask.size() != bundle.targets.size()) {
    return absl::InvalidArgumentError("plan.glb: coverage masks do not match the targets");
  }
  const Eigen::Vector3d offset = OriginOffset(bundle);
  auto stored = [&](const v1::Vec3& v) {  // plan frame -> the bundle's stored frame
    return Eigen::Vector3f(static_cast<float>(v.x() - offset.x()),
                           static_cast<float>(v.y() - offset.y()),
                           static_cast<float>(v.z() - offset.z()));
  };
  SceneWriter w;
  const int root = w.Node("covplan plan", -1);
  const double h = std::sqrt(0.5);
  w.node(root).rotation = {-h, 0, 0, h};  // z up -> y up: -90 degrees about x
  tinygltf::Value::Object root_extras;
  root_extras["frame_id"] = Text(plan.frame_id());
  root_extras["stop_count"] = Integer(plan.viewpoints_size());
  root_extras["storey_count"] = Integer(static_cast<int64_t>(bundle.storeys.size()));
  const int frame = w.Node("plan frame", root);
  w.node(frame).translation = {offset.x(), offset.y(), offset.z()};

  // The building, a node per storey.
  const TriangleMesh& mesh = bundle.mesh;
  const int building = w.Material("building", kBuilding);
  std::vector<std::vector<uint32_t>> storey_triangles(std::max<size_t>(bundle.storeys.size(), 1));
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const int s = StoreyOf(bundle.storeys, mesh.centroid(t).z());
    storey_triangles[std::clamp<size_t>(s, 0, storey_triangles.size() - 1)].push_back(t);
  }
  for (size_t s = 0; s < storey_triangles.size(); ++s) {
    Points points;
    std::vector<uint32_t> indices;
    std::unordered_map<uint32_t, uint32_t> local;
    for (uint32_t t : storey_triangles[s]) {
      for (uint32_t v : mesh.triangles[t]) {
        auto [it, added] = local.emplace(v, static_cast<uint32_t>(points.size()));
        if (added) points.push_back(mesh.vertices[v]);
        indices.push_back(it->second);
      }
    }
    const std::string name = absl::StrFormat("building storey %d", s);
    const int node =
        PointsNode(w, name, frame, points, TINYGLTF_MODE_TRIANGLES, building, &indices);
    tinygltf::Value::Object extras;
    extras["storey"] = Integer(static_cast<int64_t>(s));
    if (s < bundle.storeys.size()) {
      extras["name"] = Text(bundle.storeys[s].name);
      extras["height_m"] = Number(bundle.storeys[s].height_m);
    }
    w.node(node).extras = tinygltf::Value(extras);
  }

  // The route.
  Points route;
  for (const auto& p : plan.route()) route.push_back(stored(p));
  if (route.size() < 2) route.clear();  // a strip needs two points
  PointsNode(w, "route", frame, route, TINYGLTF_MODE_LINE_STRIP, w.Material("route", kRoute));

  // The stops: three shared meshes placed per stop.
  const int stop_material = w.Material("stop", kStop);
  auto shared_mesh = [&](const std::string& name, void (*make)(Points&, std::vector<uint32_t>&)) {
    Points p;
    std::vector<uint32_t> t;
    make(p, t);
    return w.Mesh(name, w.Positions(p), w.Indices(t), TINYGLTF_MODE_TRIANGLES, stop_material);
  };
  const int arrow = shared_mesh("stop heading", Arrow);
  const int post = shared_mesh("stop post", Post);
  const int sensor = shared_mesh("stop sensor", Octahedron);
  for (int k = 0; k < plan.viewpoints_size(); ++k) {
    const v1::Viewpoint& v = plan.viewpoints(k);
    const Eigen::Vector3f base = stored(v.base_position());
    const double yaw = StopHeadingRad(plan, k);
    const int node = w.Node(absl::StrFormat("stop %d", k + 1), frame, arrow);
    w.node(node).translation = {base.x(), base.y(), base.z()};
    w.node(node).rotation = {0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
    tinygltf::Value::Object extras;
    extras["order"] = Integer(k + 1);
    extras["storey"] = Integer(v.storey());
    extras["reward"] = Integer(v.reward());
    extras["visible_target_count"] = Integer(v.visible_target_count());
    extras["route_distance_m"] = Number(v.route_distance_m());
    w.node(node).extras = tinygltf::Value(extras);
    const double height_m = std::max(v.position().z() - v.base_position().z(), 0.01);
    const int p = w.Node(absl::StrFormat("stop %d post", k + 1), node, post);
    w.node(p).scale = {1, 1, height_m};
    const int s = w.Node(absl::StrFormat("stop %d sensor", k + 1), node, sensor);
    w.node(s).translation = {0, 0, height_m};
  }

  // The targets by coverage state: every uncovered one; of the others every k-th past
  // max_points, so the scene stays a download (12 bytes a point).
  const size_t stride = (bundle.targets.size() + max_points - 1) / std::max<size_t>(max_points, 1);
  Points covered, uncovered, unseen;
  size_t others = 0;
  for (size_t t = 0; t < bundle.targets.size(); ++t) {
    const Eigen::Vector3f& p = bundle.targets[t].position;
    if (!mask[t] && seen[t]) {
      uncovered.push_back(p);
    } else if (others++ % std::max<size_t>(stride, 1) == 0) {
      (mask[t] ? covered : unseen).push_back(p);
    }
  }
  root_extras["covered_point_stride"] = Integer(static_cast<int64_t>(std::max<size_t>(stride, 1)));
  w.node(root).extras = tinygltf::Value(root_extras);
  PointsNode(w, "targets covered", frame, covered, TINYGLTF_MODE_POINTS,
             w.Material("covered", kCovered));
  PointsNode(w, "targets not covered", frame, uncovered, TINYGLTF_MODE_POINTS,
             w.Material("not covered", kUncovered));
  PointsNode(w, "targets not observable", frame, unseen, TINYGLTF_MODE_POINTS,
             w.Material("not observable", kUnseen));

  tinygltf::Scene scene;
  scene.name = "covplan plan";
  scene.nodes = {root};
  w.model().scenes.push_back(std::move(scene));
  w.model().defaultScene = 0;
  std::ostringstream out;
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToStream(&w.model(), out, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    return absl::InternalError("plan.glb: the glTF writer failed");
  }
  return out.str();
}

}  // namespace covplan
