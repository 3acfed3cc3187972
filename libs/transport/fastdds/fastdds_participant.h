// Fast DDS 2.9 backend of libs/transport (internal header).
//
// Contract: CreateFastDdsParticipant() takes the participant QoS from the embedded
// tuning profile (deploy/dds/fastdds.xml, profile "softarm_participant"), applies the
// settings' interface / peers on top, and creates a participant with one publisher and
// one subscriber; throws TransportError when Fast DDS refuses. Only the UDPv4 transport
// is used (no shared memory, no data sharing). Readers are notified by a Fast DDS
// listener that only sets a flag and signals a condition variable; user code never runs
// on Fast DDS threads. Threading and blocking otherwise as in transport.h.
#ifndef SOFTARM_LIBS_TRANSPORT_FASTDDS_FASTDDS_PARTICIPANT_H_
#define SOFTARM_LIBS_TRANSPORT_FASTDDS_FASTDDS_PARTICIPANT_H_

#include <chrono>
#include <memory>

#include "libs/transport/transport.h"

namespace softarm::transport::fastdds {

std::unique_ptr<Participant> CreateFastDdsParticipant(const TransportSettings& settings);

// The participant announcement period CreateFastDdsParticipant() would use for
// `settings` (loads the profiles, creates nothing): 1 s where the profile leaves Fast
// DDS's default of 3 s, the profile's own otherwise, Fast DDS's own for a discovery
// server client. For tests. Throws TransportError as CreateFastDdsParticipant().
std::chrono::milliseconds AnnouncementPeriod(const TransportSettings& settings);

}  // namespace softarm::transport::fastdds

#endif  // SOFTARM_LIBS_TRANSPORT_FASTDDS_FASTDDS_PARTICIPANT_H_
