// Model import: meshes through assimp, IFC through web-ifc (ifc_loader.h; LoadMesh returns its
// triangles without the BIM semantics). The formats read are the extensions in LoadMesh's
// kSupported table (mesh_loader.cc); any other is refused before an importer sees it.
//
// Contract: returns the triangles in the file's own coordinates (node transforms applied,
// nothing else), one element per assimp node (its name, else the mesh's name), or an error
// that names the file and what assimp said. Points and lines are dropped. No validation here:
// that is ValidateAndClean's job, after the transform.
//
// Safety: third-party importers crash, hang or allocate without end on some inputs (assimp 5.2.5
// on crafted PLY, FBX, COLLADA files). A process that must outlive a bad file runs this in a
// child: the CLI through LoadOrConvertInChild (sandboxed_conversion.h), the server through
// covplan-convert (server/converter_main.cc).
#ifndef COVPLAN_CORE_MODEL_MESH_LOADER_H_
#define COVPLAN_CORE_MODEL_MESH_LOADER_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path);

// The model formats LoadMesh reads, for help texts and errors: "IFC (IFC2X3, IFC4, IFC4X3), OBJ,
// PLY, ..." from the same table LoadMesh checks extensions against.
std::string SupportedFormats();

// True when the extension of `path` is one LoadMesh reads (kSupported).
bool IsSupportedFormat(const std::string& path);

// Lower-case file extension without the dot ("ifc", "ply", ...).
std::string FileExtension(const std::string& path);

// assimp hands these formats over Y-up (glTF is Y-up by specification; DAE and FBX are converted
// to Y-up). IFC comes back Z-up from the web-ifc reader.
bool FormatIsYUp(const std::string& path);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_MESH_LOADER_H_
