#include "core/model/internal/collada_precheck.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/model/mesh_loader.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

// One triangle, the way assimp's own exporter writes COLLADA 1.4.1.
const char kTriangle[] = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="g" name="wall">
      <mesh>
        <source id="g-pos">
          <float_array id="g-pos-array" count="9">0 0 0 1 0 0 0 1 0</float_array>
          <technique_common>
            <accessor source="#g-pos-array" count="3" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="g-vtx"><input semantic="POSITION" source="#g-pos"/></vertices>
        <triangles count="1"><input semantic="VERTEX" source="#g-vtx" offset="0"/><p>0 1 2</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="s"><node id="n" name="wall"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";

// kTriangle with each `from` replaced by its `to` (each must occur).
std::string Edited(const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = kTriangle;
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  return text;
}

std::string Write(const std::string& name, const std::string& text) {
  return testing_util::WriteInFreshDir("collada_precheck", name, text);
}

const char kVertexInput[] = R"(<input semantic="VERTEX" source="#g-vtx" offset="0"/>)";
const char kVertices[] =
    R"(<vertices id="g-vtx"><input semantic="POSITION" source="#g-pos"/></vertices>)";

// A colour source of float4x4 params: assimp copies its 16 "components" into a 4-float colour.
const char kMatrixColours[] = R"(<source id="g-col">
          <float_array id="g-col-array" count="48">0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0</float_array>
          <technique_common>
            <accessor source="#g-col-array" count="3" stride="16"><param name="R" type="float4x4"/></accessor>
          </technique_common>
        </source>
        <vertices)";

struct Case {
  const char* name;
  std::vector<std::pair<std::string, std::string>> edits;
  const char* message;
};

// Each of these makes assimp 5.2.5 loop, allocate as much as a count says, overflow its stack or
// read past a list, or breaks a rule of COLLADA that assimp relies on (the first: the dae fuzz
// target's out-of-memory input, one byte changed in the sample's <p>, here an 'x'); the loader
// refuses them before assimp sees them.
TEST(ColladaPrecheck, WhatAssimpWouldTrustIsRefused) {
  std::string nested, closed;
  for (int i = 0; i < 1001; ++i) {
    nested += "<node>";
    closed += "</node>";
  }
  const std::vector<Case> kCases = {
      {"index-not-a-number.dae",
       {{"<p>0 1 2</p>", "<p>0 1x2</p>"}},
       "<p> of <triangles> holds 'x'"},
      {"array-count.dae", {{R"(count="9")", R"(count="99999999999")"}}, "bytes can hold"},
      {"count-not-a-number.dae",
       {{R"(<triangles count="1">)", R"(<triangles count="0x10">)"}},
       R"(count="0x10" is not a whole number)"},
      {"indices-past-the-file.dae",
       {{R"(<triangles count="1">)", R"(<triangles count="900">)"},
        {R"(offset="0"/>)", R"(offset="400"/>)"}},
       "2700 vertices of 401 indices each: more than the file's"},
      {"no-vertex-input.dae",
       {{kVertexInput, R"(<input semantic="NORMAL" source="#g-pos" offset="0"/>)"}},
       R"(<triangles> has no <input semantic="VERTEX"> before its <p>)"},
      {"vertices-without-position.dae",
       {{R"(<input semantic="POSITION" source="#g-pos"/>)",
         R"(<input semantic="NORMAL" source="#g-pos"/>)"}},
       "<triangles>'s vertices have no position"},
      {"vertices-after-the-triangles.dae",
       {{kVertices, ""}, {"</triangles>", std::string("</triangles>") + kVertices}},
       "<triangles>'s vertices have no position"},
      {"polylist-counts-after-its-indices.dae",
       {{R"(<triangles count="1">)", R"(<polylist count="1">)"},
        {"</triangles>", "<vcount>3</vcount></polylist>"}},
       "<polylist> of 1 polygons has 0 vertex counts (<vcount>) before its <p>"},
      // The dae fuzz target's null read: a garbled count attribute, so assimp keeps no values.
      {"array-without-count.dae",
       {{R"(<float_array id="g-pos-array" count="9">)", R"(<float_array id="g-pos-array">)"}},
       "reads 3 x 3 values from offset 0 of array \"g-pos-array\", which holds 0"},
      {"accessor-past-its-array.dae",
       {{R"(count="3" stride="3")", R"(count="4" stride="3")"}, {"<p>0 1 2</p>", "<p>0 1 3</p>"}},
       "reads 4 x 3 values from offset 0 of array \"g-pos-array\", which holds 9"},
      {"stride-below-params.dae",
       {{R"(count="3" stride="3")", R"(count="3" stride="2")"}},
       "<accessor> stride 2 is less than its 3 values"},
      {"positions-from-names.dae",
       {{R"(<float_array id="g-pos-array" count="9">0 0 0 1 0 0 0 1 0</float_array>)",
         R"(<Name_array id="g-pos-array" count="9">a b c d e f g h i</Name_array>)"}},
       R"(<input semantic="POSITION"> reads source "g-pos" of names)"},
      {"colour-of-matrices.dae",
       {{"<vertices", kMatrixColours},
        {kVertexInput,
         std::string(kVertexInput) + R"(<input semantic="COLOR" source="#g-col" offset="0"/>)"}},
       "of 16 values per colour (at most 4: RGBA)"},
      {"id-twice.dae", {{R"(id="g-pos-array")", R"(id="g-pos")"}}, R"(id "g-pos" is used again)"},
      {"controller.dae",
       {{"<library_geometries>",
         R"(<library_controllers><controller id="c"><skin source="#g"/></controller></library_controllers>
  <library_geometries>)"}},
       "controllers (skins, morphs) are not supported"},
      {"not-xml.dae", {{"</triangles>", "</triangle>"}}, "not well-formed XML"},
      {"nodes-nested-deep.dae",
       {{R"(<visual_scene id="s">)", R"(<visual_scene id="s">)" + nested + closed}},
       "nested more than 1000 deep"},
  };
  for (const Case& c : kCases) {
    const std::string path = Write(c.name, Edited(c.edits));
    const auto s = internal::PrecheckCollada(path);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(s.message().find(c.message), std::string::npos) << c.name << ": " << s;
    EXPECT_NE(s.message().find("not a readable COLLADA file: line "), std::string::npos) << s;
    const auto mesh = LoadMesh(path);
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(mesh.status().message().find(c.message), std::string::npos) << mesh.status();
  }
}

TEST(ColladaPrecheck, ValidFilesReachTheImporter) {
  const std::vector<Case> kCases = {
      {"triangle.dae", {}, ""},
      {"polylist.dae",
       {{R"(<triangles count="1">)", R"(<polylist count="1">)"},
        {"<p>", "<vcount>3</vcount><p>"},
        {"</triangles>", "</polylist>"}},
       ""},
      // Spaces around numbers, a negative index (assimp takes it as 0), a primitive of count 0
      // without inputs, a name in windows-1252 (expat does not know it; taken byte for byte).
      {"tolerated.dae",
       {{R"(encoding="utf-8")", R"(encoding="windows-1252")"},
        {R"(name="wall")", "name=\"w\xe9ll\""},
        {R"(count="9")", R"(count=" 9 ")"},
        {"<p>0 1 2</p>", "<p>\n  -0\t1\r\n2  </p>"},
        {"</mesh>", R"(<lines count="0"><p>5 6</p></lines></mesh>)"}},
       ""},
  };
  for (const Case& c : kCases) {
    const std::string path = Write(c.name, Edited(c.edits));
    EXPECT_TRUE(internal::PrecheckCollada(path).ok())
        << c.name << ": " << internal::PrecheckCollada(path);
    const auto mesh = LoadMesh(path);
    ASSERT_TRUE(mesh.ok()) << c.name << ": " << mesh.status();
    EXPECT_EQ(mesh->triangles.size(), 1u) << c.name;
  }
}

}  // namespace
}  // namespace covplan
