# Tests of the service apps (services/learner, worker, evaluator): the real app classes
# over the in-process transport, with tiny settings, in one process each.
softarm_test(NAME services_test
             SOURCES learner_app_test.cc worker_app_test.cc evaluator_app_test.cc
                     training_run_test.cc latest_mailbox_test.cc stop_test.cc
                     json_log_formatter_test.cc ownership_test.cc outcome_test.cc
             DEPS softarm::learner_app softarm::worker_app softarm::evaluator_app softarm::wire_testing
                  nlohmann_json::nlohmann_json
             TIMEOUT 60 LABELS services)
# RigClient (services/common/rig_client.h) against a fake rig (fake_rig.h) in process.
softarm_test(NAME rig_client_test SOURCES rig_client_test.cc
             DEPS softarm::service_common softarm::arm TIMEOUT 60 LABELS services)
target_include_directories(rig_client_test PRIVATE ${PROJECT_SOURCE_DIR})
