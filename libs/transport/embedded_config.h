// The vendor tuning files of deploy/dds/, embedded at build time (internal header).
//
// Contract: constant text, nothing blocks or fails. CMake regenerates the definitions
// from deploy/dds/cyclonedds.xml and deploy/dds/fastdds.xml, so the shipped files and
// what the library applies cannot drift apart.
#ifndef SOFTARM_LIBS_TRANSPORT_EMBEDDED_CONFIG_H_
#define SOFTARM_LIBS_TRANSPORT_EMBEDDED_CONFIG_H_

#include <string_view>

namespace softarm::transport {

extern const std::string_view kEmbeddedCycloneConfig;
extern const std::string_view kEmbeddedFastDdsConfig;

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_EMBEDDED_CONFIG_H_
