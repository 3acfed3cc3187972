find_package(ZLIB REQUIRED)
softarm_library(NAME util SOURCES numbers.cc atomic_file.cc frame.cc PRIVATE_DEPS ZLIB::ZLIB)

# The build's version and git commit, regenerated at every build (cmake/version.cmake).
set(_version_cc ${CMAKE_CURRENT_BINARY_DIR}/version.cc)
add_custom_target(softarm_version_source
  COMMAND ${CMAKE_COMMAND} -DOUT=${_version_cc} -DVERSION=${PROJECT_VERSION}
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${_version_cc}
  COMMENT "" VERBATIM)
softarm_library(NAME version SOURCES ${_version_cc})
add_dependencies(softarm_version softarm_version_source)
