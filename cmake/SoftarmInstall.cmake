# Install rules and the Debian package (cpack -G DEB; deploy/package builds it portable).
#
# Layout (GNUInstallDirs, prefix /usr in the package):
#   bin/softarm, bin/softarm-learner, bin/softarm-worker, bin/softarm-evaluator, bin/softarm-rig
#   share/softarm/dds/{cyclonedds,fastdds}.xml   the vendor profiles (also compiled in, so
#                                                 the binaries never need these files)
#   lib/systemd/system/softarm-*@.service         template units (deploy/systemd)
#   share/doc/softarm/                            README, docs, example configurations
#   share/softarm/rig/                            the sample rig driver and its hidden arm
#   lib/python3/dist-packages/softarm/            the Python package (libs/python), for
#                                                 Debian's python3 of the build's version
include(GNUInstallDirs)

install(TARGETS softarm softarm-learner softarm-worker softarm-evaluator softarm-rig
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/dds/cyclonedds.xml
              ${PROJECT_SOURCE_DIR}/deploy/dds/fastdds.xml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/softarm/dds)
file(GLOB _softarm_units ${PROJECT_SOURCE_DIR}/deploy/systemd/*.service)
install(FILES ${_softarm_units} DESTINATION lib/systemd/system)
file(GLOB _softarm_docs ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${_softarm_docs}
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/examples/myrun.conf
              ${PROJECT_SOURCE_DIR}/deploy/examples/worker.env
              ${PROJECT_SOURCE_DIR}/deploy/grafana/softarm-dashboard.json
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

# A lab starts its own rig driver from the sample (docs/operations.md "Running on a real
# arm").
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/rig/sample_driver.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/softarm/rig)
install(FILES ${PROJECT_SOURCE_DIR}/deploy/rig/hidden_arm.conf
        DESTINATION ${CMAKE_INSTALL_DATADIR}/softarm/rig)

# Every key with its value, per preset, exactly as this build's `softarm config` prints
# them: generated, so the examples can never drift from the code.
set(_examples ${PROJECT_BINARY_DIR}/examples)
foreach(_preset default paper)
  add_custom_command(OUTPUT ${_examples}/${_preset}.conf
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_examples}
    COMMAND softarm config --preset ${_preset} > ${_examples}/${_preset}.conf
    DEPENDS softarm VERBATIM)
  list(APPEND _example_files ${_examples}/${_preset}.conf)
endforeach()
add_custom_target(softarm_example_configs ALL DEPENDS ${_example_files})
install(FILES ${_example_files} DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

set(CPACK_PACKAGE_NAME softarm)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR softarm)
set(CPACK_PACKAGE_CONTACT "softarm maintainers <softarm@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "distributed DDPG training of open-loop policies for a hydraulic soft arm")
set(CPACK_PACKAGE_DESCRIPTION
    "Rollout workers, learner and evaluator over Fast DDS or Cyclone DDS, and the softarm CLI.")
set(CPACK_PACKAGE_INSTALL_DIRECTORY softarm)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Depends from the libraries the binaries link (dpkg-shlibdeps); Cyclone's security
# plugins are dlopen()ed from libddsc0debian, which shlibdeps already names.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
if(TARGET softarm_python)
  # The extension module is built for one interpreter version and imports numpy; neither
  # is a shared library dpkg-shlibdeps would see.
  math(EXPR _py_next "${Python_VERSION_MINOR} + 1")
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}), python3 (<< ${Python_VERSION_MAJOR}.${_py_next}), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "openssl")
include(CPack)
