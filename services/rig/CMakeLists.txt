# The rig app as a library (tests/rig runs it over the in-process transport) and the
# softarm-rig process, which gives it a DDS participant and the e-stop signals.
softarm_library(NAME rig_app SOURCES rig_app.cc DEPS softarm::service_common softarm::rig spdlog::spdlog)
add_executable(softarm-rig main.cc)
target_link_libraries(softarm-rig PRIVATE softarm::rig_app)
softarm_target_settings(softarm-rig)
