# libs/wire (floor 1, namespace softarm::wire): what every message and file must look
# like, on protobuf and util (a Verdict as a util::Status): versions, limits, reject
# reasons and the validators of every message; libs/transport's Subscriber runs them. The codecs that build domain types
# live next to those types (libs/nn/network_codec.h, libs/rl/transitions_codec.h,
# libs/eval/reports_codec.h, libs/policy/policy_file.h), so wire includes no library.
softarm_library(NAME wire
  SOURCES verdict.cc transitions.cc weights.cc metrics.cc reports.cc policy.cc rig.cc
  DEPS softarm::proto softarm::util)

# Deterministic sample messages for tests and benches only.
softarm_library(NAME wire_testing SOURCES sample_messages.cc DEPS softarm::wire softarm::proto)
