# Floors 5-7: one process per folder, wired from the libraries. All binaries land in
# <build>/bin so that `softarm train` finds its siblings.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
add_subdirectory(common)
add_subdirectory(worker)
add_subdirectory(learner)
add_subdirectory(evaluator)
add_subdirectory(rig)
add_subdirectory(train)
add_subdirectory(cli)
