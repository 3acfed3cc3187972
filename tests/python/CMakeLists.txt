# The Python package (libs/python) through pytest (python3-pytest), one ctest per file, on
# Debian's interpreter with PYTHONPATH=<build>/python. python_env_trace is the C++ side
# the results are compared with; the CLI (softarm play) is the other.
if(NOT TARGET softarm_python)
  return()
endif()
add_executable(python_env_trace env_trace.cc)
target_link_libraries(python_env_trace PRIVATE softarm::service_common softarm::policy
                      softarm::nn_codec softarm::env)
softarm_target_settings(python_env_trace)

set(_env
  PYTHONPATH=${PROJECT_BINARY_DIR}/python
  SOFTARM_BIN=$<TARGET_FILE:softarm>
  SOFTARM_ENV_TRACE=$<TARGET_FILE:python_env_trace>
  PYTHONDONTWRITEBYTECODE=1)
foreach(_name model env policy runs docs)
  add_test(NAME python.${_name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.sh ${Python_EXECUTABLE}
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_${_name}.py)
  set_tests_properties(python.${_name} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 300
                       LABELS python SKIP_RETURN_CODE 77)
endforeach()
