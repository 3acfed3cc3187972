add_executable(softarm-worker main.cc worker_app.cc)
target_link_libraries(softarm-worker PRIVATE softarm::service_common)
softarm_target_settings(softarm-worker)
