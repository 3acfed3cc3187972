# The evaluator app as a library (tests/services runs it over the in-process transport) and
# the softarm-evaluator process, which gives it a DDS participant.
softarm_library(NAME evaluator_app SOURCES evaluator_app.cc DEPS softarm::service_common spdlog::spdlog)
add_executable(softarm-evaluator main.cc)
target_link_libraries(softarm-evaluator PRIVATE softarm::evaluator_app)
softarm_target_settings(softarm-evaluator)
