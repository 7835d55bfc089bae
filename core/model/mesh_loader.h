// Model import: meshes through assimp (OBJ, PLY, STL, glTF/GLB, DAE, FBX), IFC through web-ifc
// (ifc_loader.h; LoadMesh returns its triangles without the BIM semantics).
//
// Contract: returns the triangles in the file's own coordinates (node transforms applied,
// nothing else), one element per assimp node (its name, else the mesh's name), or an error
// that names the file and what assimp said. Points and lines are dropped. No validation here:
// that is ValidateAndClean's job, after the transform.
//
// Safety: third-party importers crash on some inputs (assimp 5.2.5 on crafted PLY, FBX, COLLADA
// files). A process that must survive (the server) runs this in a child process, e.g.
// `covplan convert`, never in-process.
#ifndef COVPLAN_CORE_MODEL_MESH_LOADER_H_
#define COVPLAN_CORE_MODEL_MESH_LOADER_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path);

// Lower-case file extension without the dot ("ifc", "ply", ...).
std::string FileExtension(const std::string& path);

// assimp hands these formats over Y-up (glTF is Y-up by specification; DAE and FBX are converted
// to Y-up). IFC comes back Z-up from the web-ifc reader.
bool FormatIsYUp(const std::string& path);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_MESH_LOADER_H_
