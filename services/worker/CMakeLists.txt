# The worker app as a library (tests/services runs it over the in-process transport) and
# the softarm-worker process, which gives it a DDS participant.
softarm_library(NAME worker_app SOURCES worker_app.cc DEPS softarm::service_common spdlog::spdlog)
add_executable(softarm-worker main.cc)
target_link_libraries(softarm-worker PRIVATE softarm::worker_app)
softarm_target_settings(softarm-worker)
