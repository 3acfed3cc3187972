// Binary sum tree over non-negative priorities, for proportional prioritized replay.
//
// Contract: Set() and Find() are O(log capacity) and never allocate; sums are kept in
// double so that 1e8 leaves of small priorities do not drown in rounding. Find(u) for
// u in [0, Total()) returns a leaf whose prefix-sum interval contains u, never a leaf of
// zero priority. Priorities must be finite and >= 0 (asserted).
#ifndef SOFTARM_LIBS_RL_SUM_TREE_H_
#define SOFTARM_LIBS_RL_SUM_TREE_H_

#include <cstddef>
#include <cstdint>
#include <memory>

namespace softarm::rl {

class SumTree {
 public:
  SumTree() = default;
  explicit SumTree(std::size_t capacity);

  // Bytes a tree of `capacity` leaves allocates.
  static std::uint64_t BytesFor(std::size_t capacity);

  void Set(std::size_t index, double priority);
  double Get(std::size_t index) const { return nodes_[leaves_ + index]; }
  double Total() const { return nodes_[1]; }
  std::size_t Find(double u) const;
  std::size_t capacity() const { return capacity_; }

 private:
  std::size_t capacity_ = 0;
  std::size_t leaves_ = 0;  // capacity rounded up to a power of two
  // Heap layout: node 1 is the root, node i has children 2i and 2i+1, leaves start at
  // leaves_.
  std::unique_ptr<double[]> nodes_;
};

}  // namespace softarm::rl

#endif  // SOFTARM_LIBS_RL_SUM_TREE_H_
