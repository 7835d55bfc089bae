// Shared helpers for the model-stage tests: small meshes built in code, paths of the bundled
// samples, and a robot profile with a chosen size.
#ifndef COVPLAN_TESTS_SUPPORT_TEST_MESHES_H_
#define COVPLAN_TESTS_SUPPORT_TEST_MESHES_H_

#include <string>

#include "core/model/model_bundle.h"
#include "core/model/triangle_mesh.h"
#include "covplan/v1/profiles.pb.h"

namespace covplan::testing_util {

// Closed box with outward winding, one element named `name`.
TriangleMesh MakeBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                     const std::string& name = "box");

// A file under the repository's data/ folder.
std::string DataPath(const std::string& relative);

// A third-party building under ../shared/models beside the checkout (or $COVPLAN_SHARED_MODELS):
// they are never copied into the repository. Empty when the file is not there.
std::string SharedModelPath(const std::string& relative);

// In a test: `path` = the shared model's path, or the test is skipped saying which file is
// missing and where it was looked for.
#define COVPLAN_SHARED_MODEL_OR_SKIP(path, relative)                                        \
  const std::string path = ::covplan::testing_util::SharedModelPath(relative);              \
  if (path.empty()) {                                                                       \
    GTEST_SKIP() << "shared model " << (relative) << " is not in "                          \
                 << ::covplan::testing_util::SharedModelsDir()                              \
                 << " (CI has ../shared beside the checkout; COVPLAN_SHARED_MODELS points " \
                    "elsewhere)";                                                           \
  }

std::string SharedModelsDir();

// A fresh empty folder for one test.
std::string FreshDir(const std::string& name);

void WriteText(const std::string& path, const std::string& text);

// Writes `bytes` to a file `name` in a fresh folder of its own (CTest runs tests in parallel
// processes, so two tests never share a folder); returns its path.
std::string WriteInFreshDir(const std::string& folder, const std::string& name,
                            const std::string& bytes);

v1::RobotProfile Robot(double radius_m, double max_step_m = 0.2, double height_m = 1.0);

// The bundled artificial building converted for the spot profile, once per test process.
const ModelBundle& ArtificialBundle();

}  // namespace covplan::testing_util

#endif  // COVPLAN_TESTS_SUPPORT_TEST_MESHES_H_
