# Floor 4: a trained policy as a C header, an ONNX model or JSON (softarm export).
find_package(nlohmann_json 3.2 REQUIRED)
# onnx_subset.proto: the needed part of ONNX's schema, compiled here (see its header).
add_library(softarm_onnx_proto onnx_subset.proto)
target_link_libraries(softarm_onnx_proto PUBLIC protobuf::libprotobuf)
target_include_directories(softarm_onnx_proto PUBLIC ${PROJECT_BINARY_DIR})
protobuf_generate(TARGET softarm_onnx_proto IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/libs/export)
softarm_library(NAME export
  SOURCES policy_export.cc
  DEPS softarm::policy softarm::arm softarm::nn softarm::proto softarm::actuation
  PRIVATE_DEPS softarm_onnx_proto softarm::version nlohmann_json::nlohmann_json)
