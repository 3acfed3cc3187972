# The installable product: the Debian package (deploy/package) unpacked and run outside
# the source tree, and its systemd units. Builds its own portable tree (build-package/),
# minutes on a cold compiler cache.
add_test(NAME deploy.package_installs_and_trains
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy.package_installs_and_trains PROPERTIES TIMEOUT 1500 LABELS deploy
                     SKIP_RETURN_CODE 77)
