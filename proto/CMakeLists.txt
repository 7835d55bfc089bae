# Generated protobuf code lives in small libraries: its headers are heavy, so only the
# translation units that serialise include them. The gRPC service stubs are a library of their
# own, linked only by the server and the remote client.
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

set(COVPLAN_SERVICE_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/service.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
add_library(covplan_service_proto STATIC ${COVPLAN_SERVICE_PROTO})
protobuf_generate(TARGET covplan_service_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET covplan_service_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(covplan_service_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(covplan_service_proto PUBLIC covplan_proto gRPC::grpc++)
