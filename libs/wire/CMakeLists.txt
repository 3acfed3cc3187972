# libs/wire: every message's and file's schema in one place (namespace softarm::wire).
# Three targets because the schema must sit below the transport while the codecs need
# the domain libraries they convert from:
#   softarm::wire          versions, limits, reject reasons and the validators of every
#                          message (proto only); libs/transport's Subscriber runs them.
#   softarm::wire_network  nn::Mlp <-> proto::Network (below libs/rl, whose checkpoints
#                          store networks).
#   softarm::wire_codecs   transitions, evaluation reports and policy files.
# softarm::wire_testing holds deterministic sample messages for tests and benches only.
softarm_library(NAME wire
  SOURCES verdict.cc transitions.cc weights.cc metrics.cc reports.cc policy.cc
  DEPS softarm::proto)

softarm_library(NAME wire_network SOURCES network_codec.cc DEPS softarm::wire softarm::nn)

softarm_library(NAME wire_codecs
  SOURCES transitions_codec.cc reports_codec.cc policy_file.cc
  DEPS softarm::wire softarm::wire_network softarm::rl softarm::eval softarm::env softarm::nn
       softarm::proto
  PRIVATE_DEPS softarm::util)

softarm_library(NAME wire_testing SOURCES sample_messages.cc DEPS softarm::wire softarm::proto)
