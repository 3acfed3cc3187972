# Protobuf schemas shared by the libraries and services. Generated headers are
# included as "proto/<name>.pb.h" (generated into <build>/proto/); imports between files in
# proto/ name the file only (import "network.proto";) so the generated includes resolve.
set(SOFTARM_PROTOS
  identity.proto
  network.proto
  checkpoint.proto
  transitions.proto
  weights.proto
  metrics.proto
  evaluation.proto
  policy.proto
  policy_file.proto
  rig.proto
  gemm_plan.proto
)
if(SOFTARM_PROTOS)
  add_library(softarm_proto ${SOFTARM_PROTOS})
  add_library(softarm::proto ALIAS softarm_proto)
  target_link_libraries(softarm_proto PUBLIC protobuf::libprotobuf)
  target_include_directories(softarm_proto PUBLIC ${PROJECT_BINARY_DIR})
  protobuf_generate(TARGET softarm_proto IMPORT_DIRS ${PROJECT_SOURCE_DIR}
                    PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/proto)
endif()
