# Exports run through the real binary: play a schedule, export, compile/check, compare.
find_package(nlohmann_json 3.2 REQUIRED)
softarm_test(NAME export_test SOURCES export_test.cc
  DEPS softarm::export softarm::policy softarm::env nlohmann_json::nlohmann_json TIMEOUT 180)
target_compile_definitions(export_test PRIVATE SOFTARM_BIN="$<TARGET_FILE:softarm>"
  SOFTARM_ONNX_PROTO="${PROJECT_SOURCE_DIR}/libs/export/onnx_subset.proto")
add_dependencies(export_test softarm)
