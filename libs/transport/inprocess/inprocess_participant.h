// The third transport backend: topics inside one process, no network, no vendor.
//
// Contract
// - What it does: participants created with the same (domain_id, run id) share every
//   topic within this process; other domains or runs never see each other. Each write
//   copies the payload once and delivers it to every reader of the topic at once, with
//   the QoS of the topic table (qos.h) as the apps rely on it:
//   * keep-last readers keep the newest `depth` samples, older ones are dropped;
//   * keep-all readers (transitions) hold at most `depth`; a reliable writer then blocks
//     until every keep-all reader has room, up to max_blocking, and Write() returns false
//     when that ran out (nothing was delivered) - the back-pressure of DDS;
//   * transient-local writers keep their newest writer_depth samples, and a reader that
//     joins later receives them (the late-joiner weights and transitions of DDS).
//   Request/reply (request_reply.h) works unchanged on top, as on DDS.
// - What blocks: Write() as above; WaitForData() up to its timeout or Wake().
// - What fails: nothing beyond CheckSettings() (TransportError from CreateParticipant).
// - Matching is immediate: a reader matches every writer of its topic from the moment
//   both exist, and WaitForAcknowledgments() is true at once (delivery is synchronous).
// - Threading and ownership as in transport.h: readers and writers keep their topic
//   alive, so any destruction order is fine.
#ifndef SOFTARM_LIBS_TRANSPORT_INPROCESS_INPROCESS_PARTICIPANT_H_
#define SOFTARM_LIBS_TRANSPORT_INPROCESS_INPROCESS_PARTICIPANT_H_

#include <memory>

#include "libs/transport/transport.h"

namespace softarm::transport::inprocess {

std::unique_ptr<Participant> CreateInProcessParticipant(const TransportSettings& settings);

}  // namespace softarm::transport::inprocess

#endif  // SOFTARM_LIBS_TRANSPORT_INPROCESS_INPROCESS_PARTICIPANT_H_
