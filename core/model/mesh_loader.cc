#include "core/model/mesh_loader.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <unordered_map>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/model/ifc_loader.h"
#include "core/model/internal/ply_header_check.h"
#include "core/util/file_io.h"
#include "core/util/utf8.h"

namespace covplan {
namespace {

constexpr size_t kMaxElementNameBytes = 512;

void CollectNode(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent,
                 std::unordered_map<std::string, uint32_t>& element_ids, TriangleMesh& mesh) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& in = *scene.mMeshes[node.mMeshes[m]];
    if (!(in.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    // Names end up in protobuf strings (plans, element reports): valid UTF-8 only.
    std::string name = ToValidUtf8(node.mName.length > 0 ? node.mName.C_Str() : in.mName.C_Str(),
                                   kMaxElementNameBytes);
    if (name.empty()) name = "mesh_" + std::to_string(node.mMeshes[m]);
    auto [it, inserted] =
        element_ids.emplace(name, static_cast<uint32_t>(mesh.element_names.size()));
    if (inserted) mesh.element_names.push_back(name);
    const auto base = static_cast<uint32_t>(mesh.vertices.size());
    for (unsigned v = 0; v < in.mNumVertices; ++v) {
      const aiVector3D p = transform * in.mVertices[v];
      mesh.vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < in.mNumFaces; ++f) {
      const aiFace& face = in.mFaces[f];
      if (face.mNumIndices != 3) continue;
      mesh.triangles.push_back(
          {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
      mesh.triangle_element.push_back(it->second);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    CollectNode(scene, *node.mChildren[c], transform, element_ids, mesh);
  }
}

}  // namespace

std::string FileExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool FormatIsYUp(const std::string& path) {
  const std::string ext = FileExtension(path);
  return ext == "gltf" || ext == "glb" || ext == "dae" || ext == "fbx";
}

namespace {

// Only the formats the fuzz targets cover (fuzz/CMakeLists.txt) reach assimp: it has readers
// for forty more, and picks one by content for an extension it does not know.
constexpr std::string_view kSupported[] = {"ifc", "obj", "ply", "stl", "gltf", "glb", "dae", "fbx"};

}  // namespace

bool IsSupportedFormat(const std::string& path) {
  const std::string ext = FileExtension(path);
  return std::find(std::begin(kSupported), std::end(kSupported), ext) != std::end(kSupported);
}

std::string SupportedFormats() {
  std::string out;
  for (std::string_view e : kSupported) {
    std::string name = absl::AsciiStrToUpper(std::string(e));
    if (e == "ifc") name = "IFC (IFC2X3, IFC4, IFC4X3)";
    if (e == "gltf") name = "glTF";
    if (e == "glb") name = "GLB";
    absl::StrAppend(&out, out.empty() ? "" : ", ", name);
  }
  return out;
}

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError("model file not found: " + path);
  }
  if (std::filesystem::file_size(path, ec) == 0) {
    return absl::InvalidArgumentError("model file is empty: " + path);
  }
  const std::string ext = FileExtension(path);
  if (!IsSupportedFormat(path)) {
    std::string supported;
    for (std::string_view e : kSupported) {
      absl::StrAppend(&supported, supported.empty() ? "" : ", ", ".", std::string(e));
    }
    return absl::InvalidArgumentError(
        "cannot read model " + path + ": unsupported format " +
        (ext.empty() ? "(no file extension)" : "'." + ext + "'") + " (supported: " + supported +
        (ext == "ifczip" ? "; an .ifczip is a zip archive of one .ifc: unpack it)" : ")"));
  }
  if (ext == "ifc") {  // web-ifc, in a child process (ifc_loader.h); assimp reads meshes only
    auto ifc = LoadIfc(path);
    if (!ifc.ok()) return ifc.status();
    return std::move(ifc->mesh);
  }
  // Malformed files are the sandbox's to contain (sandboxed_conversion.h), but for two constant-
  // cost checks: a PLY header assimp would read for ever, and a .glb that is not binary glTF
  // (assimp then tries every reader on it by its content).
  absl::Status header;
  if (ext == "ply") header = internal::CheckPlyHeader(path);
  if (ext == "glb") {
    std::ifstream in(path, std::ios::binary);
    char magic[4] = {};
    in.read(magic, 4);
    if (in.gcount() != 4 || std::string(magic, 4) != "glTF") {
      header = absl::InvalidArgumentError("a .glb file must start with \"glTF\" (binary glTF)");
    }
  }
  if (!header.ok()) {
    return absl::InvalidArgumentError("cannot read model " + path + ": " +
                                      std::string(header.message()));
  }
  Assimp::Importer importer;
  // Points and lines carry no surface; drop them during import.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // ValidateDataStructure first: assimp's readers do not all check indices, and a face naming a
  // missing vertex would crash the later steps.
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  auto unreadable = [&](const std::string& why) {
    return absl::InvalidArgumentError("cannot read model " + path + ": " + why +
                                      " (supported: " + SupportedFormats() + ")");
  };
  if (scene == nullptr || scene->mRootNode == nullptr) return unreadable(importer.GetErrorString());
  // A face without vertices (e.g. a PLY face list of length 0) passes that check but aborts the
  // triangulation (an ai_assert in TriangulateProcess.cpp).
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh& am = *scene->mMeshes[m];
    for (unsigned f = 0; f < am.mNumFaces; ++f) {
      if (am.mFaces[f].mNumIndices == 0) {
        return unreadable(absl::StrFormat("face %u of mesh %u has no vertices", f, m));
      }
    }
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_SortByPType |
                                       aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mRootNode == nullptr) return unreadable(importer.GetErrorString());
  TriangleMesh mesh;
  std::unordered_map<std::string, uint32_t> element_ids;
  CollectNode(*scene, *scene->mRootNode, aiMatrix4x4(), element_ids, mesh);
  if (mesh.triangles.empty()) {
    return absl::InvalidArgumentError("model " + path +
                                      " contains no triangles (only points, lines or nothing)");
  }
  return mesh;
}

}  // namespace covplan
