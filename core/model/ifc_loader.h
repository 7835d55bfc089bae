// IFC import through web-ifc (IFC2X3, IFC4, IFC4X3): core/model/ifc/ifc_export.js runs in a
// child process under Node.js and writes the triangles with their BIM elements; this file
// starts it and reads what it wrote.
//
// Contract: the mesh is in the IFC's project frame, Z up, metres, less header.origin_offset_m
// (nonzero only for a model far from its origin). One element name per IFC element: its
// GlobalId (else "#<express id>"), aligned with header.elements. Nothing is left out here:
// which classes navigate, occlude or are targets is ApplyBimSemantics' job (bim_semantics.h).
//
// Where the reader is: $COVPLAN_IFC_EXPORTER, else <executable>/../share/covplan/ifc/
// ifc_export.js (an installed covplan's, and a build tree's, where CMake links it to the
// checkout's core/model/ifc/). Node.js is $COVPLAN_NODE, else `node` in PATH; web-ifc is the
// npm package pinned in package.json, beside the script or in the checkout's node_modules/.
//
// Errors: InvalidArgument for a file web-ifc cannot read (its message), FailedPrecondition when
// Node.js or web-ifc is missing (naming the command that installs it), DeadlineExceeded when the
// reader runs past its time limit (60 s + 30 s per MB). A crash of web-ifc ends the child only.
// Thread safety: none needed; every call uses its own scratch folder.
#ifndef COVPLAN_CORE_MODEL_IFC_LOADER_H_
#define COVPLAN_CORE_MODEL_IFC_LOADER_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/model/triangle_mesh.h"
#include "covplan/v1/bundle.pb.h"

namespace covplan {

struct IfcModel {
  TriangleMesh mesh;
  v1::IfcImportHeader header;
};

absl::StatusOr<IfcModel> LoadIfc(const std::string& path);

// Reads the reader's output file (the format is stated in ifc_export.js); DataLoss for a
// truncated or inconsistent file.
absl::StatusOr<IfcModel> DecodeIfcExport(const std::string& bytes);

// True for .ifc files (the web-ifc path).
bool IsIfcPath(const std::string& path);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_IFC_LOADER_H_
