# The learner app as a library (tests/services runs it over the in-process transport) and
# the softarm-learner process, which gives it a DDS participant.
softarm_library(NAME learner_app SOURCES learner_app.cc DEPS softarm::service_common spdlog::spdlog)
add_executable(softarm-learner main.cc)
target_link_libraries(softarm-learner PRIVATE softarm::learner_app)
softarm_target_settings(softarm-learner)
