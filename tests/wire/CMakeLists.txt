# Tests of libs/wire: one file per header, no DDS. (The subscriber running these checks
# on received samples is tested in tests/transport/boundary_test.cc.)
softarm_test(NAME wire_test
  SOURCES verdict_test.cc transitions_test.cc weights_test.cc metrics_test.cc reports_test.cc
          policy_test.cc decode_test.cc
  DEPS softarm::wire softarm::wire_testing
  TIMEOUT 30 LABELS wire)
