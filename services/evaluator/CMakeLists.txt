add_executable(softarm-evaluator main.cc evaluator_app.cc)
target_link_libraries(softarm-evaluator PRIVATE softarm::service_common)
softarm_target_settings(softarm-evaluator)
