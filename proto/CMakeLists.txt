# Generated protobuf code lives in one small library: its headers are heavy, so only the
# translation units that serialise (bundle store, profile loader, CLI) include them.
set(COVPLAN_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/geometry.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/profiles.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/bundle.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/plan.proto
)
add_library(covplan_proto STATIC ${COVPLAN_PROTOS})
protobuf_generate(TARGET covplan_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(covplan_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(covplan_proto PUBLIC protobuf::libprotobuf)
