// Checks a COLLADA (.dae) file before assimp reads it. Debian's assimp 5.2.5 trusts a COLLADA
// file's numbers and references as far as its mesh reader goes (ColladaParser::ReadPrimitives,
// ColladaLoader::CreateMesh). Found by fuzz/mesh_loader_fuzzer.cc:
//  - a float_array whose count attribute is garbled holds no values for assimp, and an accessor
//    reading positions from it reads from a null pointer (38 KB, one attribute name changed);
//  - a character in a <p> index list that is neither a digit, a sign nor a space stops its parser
//    from moving on, and it appends zeros until memory runs out (one byte of the sample changed).
// Found by reading that code, each shown with a file in collada_precheck_test.cc:
//  - it reserves what the count attributes say (an array's; a primitive's times its inputs)
//    before reading a value, and takes an accessor's count, offset and stride without comparing
//    them with its array: any count is an allocation that large, any index a read that far;
//  - a primitive without a VERTEX input reads its indices at offset -1; one whose vertices have no
//    POSITION before its <p> leaves the position list short of its faces; a polylist's <p> before
//    its <vcount> reads the vertex counts from an empty list (a null read);
//  - geometry inputs on a string array (Name_array, IDREF_array) read its empty value list, and a
//    COLOR input copies as many components as its accessor has typed params into 4 floats;
//  - it builds the node tree by recursion (20,000 nested <node>s overflow its stack);
//  - skin controllers index their weights by unchecked vertex numbers (buildings need none).
// The check parses the file as XML with expat (streaming; a file that is not well-formed XML is
// not COLLADA) and refuses each of these before assimp sees the file, naming the line. COLLADA
// asks for all of it anyway (COLLADA 1.4.1 specification: ids unique, an accessor's stride at
// least its params and its values within its array, <p> and <vcount> lists of integers). What it
// does not refuse is left to assimp, which reports its own errors (unresolved references, index
// counts that do not match). Only the attributes and elements assimp reads are looked at.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_COLLADA_PRECHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_COLLADA_PRECHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

absl::Status PrecheckCollada(const std::string& path);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_COLLADA_PRECHECK_H_
