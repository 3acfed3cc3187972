#include "libs/agent/batch_ledger.h"

namespace softarm::agent {

bool BatchLedger::Take(std::string_view worker, std::string_view incarnation, std::uint64_t seq) {
  if (incarnation.empty()) return true;
  auto it = workers_.find(worker);
  if (it == workers_.end()) it = workers_.emplace(std::string(worker), Worker{}).first;
  Worker& w = it->second;
  for (auto& [id, highest] : w.incarnations) {
    if (id != incarnation) continue;
    if (seq <= highest) {
      ++w.copies;
      ++copies_;
      return false;
    }
    highest = seq;
    return true;
  }
  if (w.incarnations.size() >= kIncarnationsKept) w.incarnations.pop_front();
  w.incarnations.emplace_back(std::string(incarnation), seq);
  return true;
}

std::uint64_t BatchLedger::copies(const std::string& worker) const {
  auto it = workers_.find(worker);
  return it == workers_.end() ? 0 : it->second.copies;
}

}  // namespace softarm::agent
