# libs/security: DDS Security material (softarm security init: CA, identities, signed
# governance and permissions, with libcrypto) and the security.* keys that point each
# process at its files. The vendor wiring is in libs/transport's backends.
find_package(OpenSSL 3.0 REQUIRED)
# Debian ships Cyclone's security plugins outside the loader's search path.
find_path(SOFTARM_CYCLONE_SECURITY_PLUGIN_DIR libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian
                /usr/lib/x86_64-linux-gnu/libddsc0debian /usr/local/lib /usr/lib
          NO_DEFAULT_PATH)
if(NOT SOFTARM_CYCLONE_SECURITY_PLUGIN_DIR)
  message(WARNING "Cyclone DDS security plugins not found (Debian: libddsc0debian); "
                  "set security.cyclone_plugins at run time")
  set(SOFTARM_CYCLONE_SECURITY_PLUGIN_DIR "" CACHE PATH "" FORCE)
endif()
softarm_library(NAME security
  SOURCES pki.cc security_settings.cc
  DEPS softarm::config softarm::transport
  PRIVATE_DEPS softarm::util OpenSSL::Crypto)
set_source_files_properties(security_settings.cc PROPERTIES COMPILE_DEFINITIONS
  "SOFTARM_CYCLONE_SECURITY_PLUGIN_DIR=\"${SOFTARM_CYCLONE_SECURITY_PLUGIN_DIR}\"")
