// Request/reply over two topics, correlated by (client_id, request_id); instantiated for
// the best-policy query as PolicyClient / PolicyServer.
//
// Contract
// - RequestClient::Call() fills in client_id and a fresh request_id, sends the request
//   and blocks until the reply with the same (client_id, request_id) arrives or the
//   timeout; nullopt on timeout. It resends the same request every resend_interval
//   while waiting, because the server's reply writer may discover this client's reply
//   reader a moment after the client saw the match (a volatile reply sent before that
//   is lost); servers must therefore treat requests as idempotent. Replies for other
//   clients and late duplicates are ignored. Call() is thread-safe: concurrent calls on
//   one client each get their own reply.
// - CallAll() is Call() that goes on listening (and resending) for `linger` after the
//   first reply and returns every reply to the request, duplicates included (one per
//   resend per server), in arrival order; empty on timeout. Callers that must hear a
//   single server (softarm pull) tell the servers apart by the replies' contents.
// - ReplyServer runs `handler` on its subscriber's dispatch thread, one request at a
//   time, copies the correlation fields into the reply and publishes it. The handler
//   should return quickly (it delays later requests); exceptions from it are counted by
//   the request subscriber (wire::RejectReason::kCallbackError) and no reply is sent.
// - Req and Rep are protobuf messages with request_id / client_id / schema_version
//   fields, a MessageTraits entry (message_topic.h) and a validator (libs/wire).
#ifndef SOFTARM_LIBS_TRANSPORT_REQUEST_REPLY_H_
#define SOFTARM_LIBS_TRANSPORT_REQUEST_REPLY_H_

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "libs/transport/pubsub.h"
#include "libs/wire/limits.h"

namespace softarm::transport {

template <class Req, class Rep>
class RequestClient {
 public:
  RequestClient(Participant& participant, std::string client_id,
                std::chrono::milliseconds resend_interval = std::chrono::milliseconds(500))
      : client_id_(std::move(client_id)),
        resend_interval_(resend_interval),
        requests_(participant),
        replies_(participant,
                 [this](Rep&& reply, const SampleMeta&) { OnReply(std::move(reply)); }) {}
  RequestClient(const RequestClient&) = delete;
  RequestClient& operator=(const RequestClient&) = delete;

  const std::string& client_id() const { return client_id_; }

  // Sends `request` and waits for its reply (see contract). Throws TransportError when
  // the request cannot be written.
  std::optional<Rep> Call(Req request, std::chrono::milliseconds timeout) {
    std::vector<Rep> all = CallAll(std::move(request), timeout, std::chrono::milliseconds(0));
    if (all.empty()) return std::nullopt;
    return std::move(all.front());
  }

  std::vector<Rep> CallAll(Req request, std::chrono::milliseconds timeout,
                           std::chrono::milliseconds linger) {
    auto deadline = std::chrono::steady_clock::now() + timeout;
    std::unique_lock lock(mu_);
    const std::uint64_t id = ++next_request_id_;
    pending_.emplace(id, std::vector<Rep>());
    bool answered = false;
    lock.unlock();
    request.set_schema_version(wire::kSchemaVersion);
    request.set_client_id(client_id_);
    request.set_request_id(id);
    // Without a matched server there is nobody to send to yet.
    const auto left = [&] {
      return std::chrono::duration_cast<std::chrono::milliseconds>(
          std::max(deadline - std::chrono::steady_clock::now(),
                   std::chrono::steady_clock::duration::zero()));
    };
    requests_.WaitForMatched(1, left());
    replies_.WaitForMatched(1, left());
    lock.lock();
    while (true) {
      lock.unlock();
      requests_.Publish(request);
      lock.lock();
      const auto resend_at =
          std::min(deadline, std::chrono::steady_clock::now() + resend_interval_);
      if (!answered) {
        cv_.wait_until(lock, resend_at, [&] { return !pending_[id].empty(); });
        if (!pending_[id].empty()) {
          answered = true;
          // After the first reply: listen `linger` longer for other servers.
          deadline = std::chrono::steady_clock::now() + linger;
        }
      } else {
        cv_.wait_until(lock, resend_at);
      }
      if (std::chrono::steady_clock::now() >= deadline) break;
    }
    std::vector<Rep> replies = std::move(pending_[id]);
    pending_.erase(id);
    return replies;
  }

 private:
  void OnReply(Rep&& reply) {
    if (reply.client_id() != client_id_) return;
    std::lock_guard lock(mu_);
    auto it = pending_.find(reply.request_id());
    if (it == pending_.end()) return;  // late: the call is over
    // Bounded: a flood of replies to one request is not kept.
    if (it->second.size() >= kMaxRepliesPerCall) return;
    it->second.push_back(std::move(reply));
    cv_.notify_all();
  }

  const std::string client_id_;
  const std::chrono::milliseconds resend_interval_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::uint64_t next_request_id_ = 0;
  static constexpr std::size_t kMaxRepliesPerCall = 64;
  std::map<std::uint64_t, std::vector<Rep>> pending_;
  Publisher<Req> requests_;
  // Last member: destroyed first, so its dispatch thread stops before the state above.
  Subscriber<Rep> replies_;
};

template <class Req, class Rep>
class ReplyServer {
 public:
  using Handler = std::function<Rep(const Req& request)>;

  ReplyServer(Participant& participant, Handler handler)
      : handler_(std::move(handler)),
        replies_(participant),
        requests_(participant, [this](Req&& request, const SampleMeta&) { OnRequest(request); }) {}
  ReplyServer(const ReplyServer&) = delete;
  ReplyServer& operator=(const ReplyServer&) = delete;

  RejectStats RequestStats() const { return requests_.Stats(); }
  std::uint64_t replies_sent() const { return replies_.last_seq(); }

 private:
  void OnRequest(const Req& request) {
    Rep reply = handler_(request);
    reply.set_schema_version(wire::kSchemaVersion);
    reply.set_request_id(request.request_id());
    reply.set_client_id(request.client_id());
    replies_.Publish(reply);
  }

  Handler handler_;
  Publisher<Rep> replies_;
  Subscriber<Req> requests_;  // last: its thread stops before the members above go
};

using PolicyClient = RequestClient<proto::PolicyRequest, proto::PolicyReply>;
using PolicyServer = ReplyServer<proto::PolicyRequest, proto::PolicyReply>;

}  // namespace softarm::transport

#endif  // SOFTARM_LIBS_TRANSPORT_REQUEST_REPLY_H_
