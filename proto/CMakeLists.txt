# Generated protobuf code lives in small libraries: its headers are heavy, so only the
# translation units that serialise include them. The gRPC service stubs are a library of their
# own, linked only by the server and the remote client.
set(COVPLAN_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/geometry.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/profiles.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/bundle.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/plan.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/execution.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/covplan/internal/gltf_subset.proto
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
# In a folder of their own, so only targets that link the stubs can include them.
set(COVPLAN_SERVICE_OUT ${CMAKE_CURRENT_BINARY_DIR}/service)
file(MAKE_DIRECTORY ${COVPLAN_SERVICE_OUT})
protobuf_generate(TARGET covplan_service_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${COVPLAN_SERVICE_OUT})
protobuf_generate(TARGET covplan_service_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${COVPLAN_SERVICE_OUT})
target_include_directories(covplan_service_proto PUBLIC ${COVPLAN_SERVICE_OUT})

# google.rpc.Status and its error details (AIP-193: ErrorInfo, BadRequest), which every error of
# the API carries, from Debian's plain copy of the googleapis files
# (golang-github-gogo-googleapis-dev; the .proto files only are used).
find_path(COVPLAN_GOOGLEAPIS_DIR google/rpc/error_details.proto
  PATHS /usr/share/gocode/src/github.com/gogo/googleapis
  DOC "a googleapis checkout (the folder holding google/rpc/)" REQUIRED)
# (protobuf_generate misplaces the outputs of files outside this folder: a command of its own.)
set(COVPLAN_RPC_OUT ${COVPLAN_SERVICE_OUT}/google/rpc)
add_custom_command(
  OUTPUT ${COVPLAN_RPC_OUT}/status.pb.cc ${COVPLAN_RPC_OUT}/status.pb.h
         ${COVPLAN_RPC_OUT}/error_details.pb.cc ${COVPLAN_RPC_OUT}/error_details.pb.h
  COMMAND protobuf::protoc -I ${COVPLAN_GOOGLEAPIS_DIR} --cpp_out=${COVPLAN_SERVICE_OUT}
          ${COVPLAN_GOOGLEAPIS_DIR}/google/rpc/status.proto
          ${COVPLAN_GOOGLEAPIS_DIR}/google/rpc/error_details.proto
  DEPENDS ${COVPLAN_GOOGLEAPIS_DIR}/google/rpc/status.proto
          ${COVPLAN_GOOGLEAPIS_DIR}/google/rpc/error_details.proto
  COMMENT "C++ code of google.rpc.Status and its error details")
add_library(covplan_rpc_proto STATIC ${COVPLAN_RPC_OUT}/status.pb.cc
  ${COVPLAN_RPC_OUT}/error_details.pb.cc)
target_include_directories(covplan_rpc_proto PUBLIC ${COVPLAN_SERVICE_OUT})
target_link_libraries(covplan_rpc_proto PUBLIC protobuf::libprotobuf)
target_link_libraries(covplan_service_proto PUBLIC covplan_proto covplan_rpc_proto gRPC::grpc++)

# The Python client package for BIM backends, into build/python (Debian's protoc and
# grpc_python_plugin): the generated covplan.v1 modules, the covplan_client helper
# (client/python) and, inside it, google.rpc's status and error details for reading an error's
# details when googleapis-common-protos is not installed, and grpc.health.v1's messages. No
# top-level grpc/ package is generated, so grpcio's own is never shadowed.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(GRPC_PYTHON_PLUGIN)
  set(COVPLAN_PY_OUT ${PROJECT_BINARY_DIR}/python)
  set(COVPLAN_ALL_PROTOS ${COVPLAN_PROTOS} ${CMAKE_CURRENT_SOURCE_DIR}/covplan/v1/service.proto)
  set(COVPLAN_PY_CLIENT_SRC ${PROJECT_SOURCE_DIR}/client/python/covplan_client)
  set(COVPLAN_PY_CLIENT_FILES ${COVPLAN_PY_CLIENT_SRC}/__init__.py ${COVPLAN_PY_CLIENT_SRC}/client.py)
  set(COVPLAN_PY_RPC_OUT ${COVPLAN_PY_OUT}/covplan_client/_googleapis)
  add_custom_command(
    OUTPUT ${COVPLAN_PY_OUT}/covplan/v1/service_pb2_grpc.py
           ${COVPLAN_PY_OUT}/covplan_client/client.py
           ${COVPLAN_PY_RPC_OUT}/google/rpc/error_details_pb2.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${COVPLAN_PY_OUT}/covplan_client
            ${COVPLAN_PY_RPC_OUT}
    COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR} --python_out=${COVPLAN_PY_OUT}
            --grpc_out=${COVPLAN_PY_OUT} --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN}
            ${COVPLAN_ALL_PROTOS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${COVPLAN_PY_OUT}/covplan_client/_health
    COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR}
            --python_out=${COVPLAN_PY_OUT}/covplan_client/_health
            ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto
    COMMAND protobuf::protoc -I ${COVPLAN_GOOGLEAPIS_DIR} --python_out=${COVPLAN_PY_RPC_OUT}
            ${COVPLAN_GOOGLEAPIS_DIR}/google/rpc/status.proto
            ${COVPLAN_GOOGLEAPIS_DIR}/google/rpc/error_details.proto
    COMMAND ${CMAKE_COMMAND} -E copy ${COVPLAN_PY_CLIENT_FILES} ${COVPLAN_PY_OUT}/covplan_client/
    DEPENDS ${COVPLAN_ALL_PROTOS} ${COVPLAN_PY_CLIENT_FILES}
            ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto
    COMMENT "Python client package of the covplan API")
  add_custom_target(covplan_python_stubs ALL
    DEPENDS ${COVPLAN_PY_OUT}/covplan/v1/service_pb2_grpc.py
            ${COVPLAN_PY_OUT}/covplan_client/client.py)
endif()
