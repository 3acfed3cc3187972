# Floor 6: the Python package `softarm` (docs/python.md). The extension module
# softarm._core (pybind11) over services/common's run configuration and the libraries
# below it, and the pure-Python half in softarm/. Both land in <build>/python/softarm, so
# `PYTHONPATH=<build>/python python3 -c "import softarm"` works from the build tree; the
# .deb installs them to /usr/lib/python3/dist-packages/softarm.
set(SOFTARM_PYTHON_INSTALL_DIR lib/python3/dist-packages
    CACHE STRING "where the .deb installs the Python package (under the prefix)")
set(_pkg ${PROJECT_BINARY_DIR}/python/softarm)

pybind11_add_module(softarm_python MODULE NO_EXTRAS
  module.cc config_bindings.cc model_bindings.cc env_bindings.cc policy_bindings.cc
  runs_bindings.cc actuation_bindings.cc)
target_include_directories(softarm_python PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_link_libraries(softarm_python PRIVATE softarm::service_common softarm::report
                      softarm::eval softarm::policy softarm::env softarm::arm softarm::actuation
                      softarm::config
                      softarm::version)
softarm_target_settings(softarm_python)
target_compile_options(softarm_python PRIVATE -fno-semantic-interposition)
set_target_properties(softarm_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${_pkg})

# The Python sources, copied next to the module at every build that changes them.
set(_py_sources __init__.py _spaces.py _runs.py)
foreach(_f ${_py_sources})
  add_custom_command(OUTPUT ${_pkg}/${_f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/softarm/${_f} ${_pkg}/${_f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/softarm/${_f} VERBATIM)
  list(APPEND _py_outputs ${_pkg}/${_f})
  install(FILES softarm/${_f} DESTINATION ${SOFTARM_PYTHON_INSTALL_DIR}/softarm)
endforeach()
add_custom_target(softarm_python_sources ALL DEPENDS ${_py_outputs})
add_dependencies(softarm_python softarm_python_sources)

install(TARGETS softarm_python LIBRARY DESTINATION ${SOFTARM_PYTHON_INSTALL_DIR}/softarm)
