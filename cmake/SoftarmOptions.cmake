# Project-wide compile settings, applied through softarm_target_settings().

if(SOFTARM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SOFTARM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SOFTARM_FUZZ needs clang (CC=clang CXX=clang++); see tests/fuzz/fuzz.sh")
  endif()
  # Coverage for libFuzzer and the sanitizers in every library the targets reach.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Applies warnings and tuning to one of our own targets (never to generated code
# from third parties, whose warnings we do not own).
function(softarm_target_settings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
                         -Wno-missing-field-initializers
                         # We never read errno after math calls; without this sqrt()
                         # counts as a memory write and blocks vectorisation.
                         -fno-math-errno
                         # Nor FP exception flags: lets branches over FP math if-convert.
                         # Neither option changes any computed value.
                         -fno-trapping-math)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12's AVX-512 intrinsics seed their pass-through operand with a self-initialised
    # variable (_mm512_undefined_ps), which -Wmaybe-uninitialized reports at every inlined
    # use: in our kernels, and in Eigen's wherever -march=native has AVX-512 (137 such
    # warnings on a Zen 5 build, none elsewhere). GCC bug 105593, fixed in GCC 13.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(SOFTARM_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(SOFTARM_NATIVE)
    # Keep GCC's default vector width for the CPU: on this EPYC (znver1) forcing
    # 256-bit vectors made the env step 25% slower.
    target_compile_options(${target} PRIVATE -march=native)
  elseif(SOFTARM_ARCH)
    target_compile_options(${target} PRIVATE -march=${SOFTARM_ARCH})
  endif()
endfunction()

# softarm_library(NAME arm SOURCES a.cc ... DEPS ...) defines softarm_<name> and the
# alias softarm::<name>, with include paths rooted at the repository.
function(softarm_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(softarm_${ARG_NAME} ${ARG_SOURCES})
  add_library(softarm::${ARG_NAME} ALIAS softarm_${ARG_NAME})
  target_include_directories(softarm_${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR}
                                                        ${PROJECT_BINARY_DIR})
  target_link_libraries(softarm_${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  softarm_target_settings(softarm_${ARG_NAME})
endfunction()

# softarm_test(NAME arm_test SOURCES ... DEPS ...) builds a GoogleTest binary and
# registers each test case with CTest.
function(softarm_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  softarm_target_settings(${ARG_NAME})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
endfunction()

# Makes every static library defined in `dir` and below it position-independent, so that
# the Python extension module (libs/python) can link them. Executables stay as they are
# (-fPIE, Debian's default). -fno-semantic-interposition keeps the code as fast as -fPIE's:
# without it -fPIC lets every global function be interposed at load time, which stops GCC
# inlining it within its own file, and nothing of ours is meant to be interposed.
function(softarm_position_independent_libraries dir)
  get_property(_targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(_t ${_targets})
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "STATIC_LIBRARY" OR _type STREQUAL "OBJECT_LIBRARY")
      set_target_properties(${_t} PROPERTIES POSITION_INDEPENDENT_CODE ON)
      target_compile_options(${_t} PRIVATE -fno-semantic-interposition)
    endif()
  endforeach()
  get_property(_subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(_d ${_subdirs})
    softarm_position_independent_libraries(${_d})
  endforeach()
endfunction()
