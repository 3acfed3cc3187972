add_executable(softarm-learner main.cc learner_app.cc)
target_link_libraries(softarm-learner PRIVATE softarm::service_common)
softarm_target_settings(softarm-learner)
