// Cyclone DDS (C API, 0.10) backend of libs/transport (internal header).
//
// Contract: CreateCycloneParticipant() creates the domain from the embedded tuning
// (deploy/dds/cyclonedds.xml) plus a generated fragment for the settings, and a
// participant in it; throws TransportError when Cyclone refuses. Several participants
// of one process on one domain share the domain (Cyclone allows one configuration per
// domain and process); a second participant asking for a different configuration of
// the same domain is refused. Threading and blocking as in transport.h; readers wait
// on a Cyclone waitset, no Cyclone listener ever calls into our code.
#ifndef SOFTARM_LIBS_TRANSPORT_CYCLONEDDS_CYCLONE_PARTICIPANT_H_
#define SOFTARM_LIBS_TRANSPORT_CYCLONEDDS_CYCLONE_PARTICIPANT_H_

#include <memory>
#include <string>

#include "libs/transport/transport.h"

namespace softarm::transport::cyclonedds {

std::unique_ptr<Participant> CreateCycloneParticipant(const TransportSettings& settings);

// The configuration string passed to dds_create_domain for `settings` (for docs/tests).
std::string CycloneConfig(const TransportSettings& settings);

}  // namespace softarm::transport::cyclonedds

#endif  // SOFTARM_LIBS_TRANSPORT_CYCLONEDDS_CYCLONE_PARTICIPANT_H_
