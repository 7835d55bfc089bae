#include "core/model/mesh_transform.h"

#include <gtest/gtest.h>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

TEST(MeshTransform, YUpBecomesZUpAndKeepsWinding) {
  // glTF is Y up: (x, y, z)_gltf = (x, z, -y)_z-up; the up-axis fix must undo exactly that.
  const Eigen::Vector3f z_up(1, 2, 3);
  const Eigen::Vector3f y_up(z_up.x(), z_up.z(), -z_up.y());
  MeshTransform t;
  const Eigen::Vector3d back = t.Matrix("x.gltf") * y_up.cast<double>();
  EXPECT_TRUE(back.isApprox(z_up.cast<double>())) << back.transpose();
  EXPECT_NEAR(t.Matrix("x.gltf").linear().determinant(), 1.0, 1e-12);  // a rotation
  EXPECT_TRUE(t.Matrix("x.ply").matrix().isIdentity());
  EXPECT_TRUE(t.Matrix("x.ifc").matrix().isIdentity());  // web-ifc's reader returns Z up
  t.up_axis = UpAxis::kZ;
  EXPECT_TRUE(t.Matrix("x.gltf").matrix().isIdentity());
}

TEST(MeshTransform, ScaleRotateTranslateInThatOrder) {
  MeshTransform t;
  t.scale = 0.001;
  t.rotation_deg = {0, 0, 90};
  t.translation_m = {10, 0, 0};
  const Eigen::Vector3d p = t.Matrix("a.obj") * Eigen::Vector3d(1000, 0, 0);
  EXPECT_TRUE(p.isApprox(Eigen::Vector3d(10, 1, 0))) << p.transpose();
}

TEST(MeshTransform, MirrorKeepsOutwardNormals) {
  TriangleMesh box = testing_util::MakeBox({0, 0, 0}, {1, 1, 1});
  const Eigen::Vector3f before = box.area_normal(0);
  Eigen::Affine3d mirror = Eigen::Affine3d::Identity();
  mirror.linear()(0, 0) = -1;
  ApplyTransform(mirror, box);
  // Triangle 0 is the bottom face (normal -z); mirroring x keeps it facing down.
  EXPECT_LT(before.z(), 0);
  EXPECT_LT(box.area_normal(0).z(), 0);
}

}  // namespace
}  // namespace covplan
