# The floors of docs/architecture.md against what libs/ and services/ include (no build
# needed; under a second).
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_floors.sh)
add_test(NAME layering.floors COMMAND ${_check} ${PROJECT_SOURCE_DIR})
add_test(NAME layering.floors_self_test COMMAND ${_check} --self-test)
set_tests_properties(layering.floors layering.floors_self_test PROPERTIES TIMEOUT 30
                     LABELS layering)
