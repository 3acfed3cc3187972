#include "libs/rl/sum_tree.h"

#include <cassert>
#include <cmath>

namespace softarm::rl {
namespace {

std::size_t RoundUpToPowerOfTwo(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

}  // namespace

SumTree::SumTree(std::size_t capacity)
    : capacity_(capacity),
      leaves_(RoundUpToPowerOfTwo(capacity)),
      nodes_(new double[2 * RoundUpToPowerOfTwo(capacity)]()) {}

std::uint64_t SumTree::BytesFor(std::size_t capacity) {
  return 2ull * RoundUpToPowerOfTwo(capacity) * sizeof(double);
}

void SumTree::Set(std::size_t index, double priority) {
  assert(index < capacity_ && std::isfinite(priority) && priority >= 0.0);
  std::size_t node = leaves_ + index;
  nodes_[node] = priority;
  // Recompute parents from their children instead of adding a delta, so rounding
  // errors do not accumulate over billions of updates.
  for (node >>= 1; node >= 1; node >>= 1) {
    nodes_[node] = nodes_[2 * node] + nodes_[2 * node + 1];
  }
}

std::size_t SumTree::Find(double u) const {
  std::size_t node = 1;
  while (node < leaves_) {
    const double left = nodes_[2 * node];
    // Go right only when the right child can hold the remainder, so that rounding never
    // lands us in an empty subtree.
    if (u < left || nodes_[2 * node + 1] <= 0.0) {
      node = 2 * node;
    } else {
      u -= left;
      node = 2 * node + 1;
    }
  }
  std::size_t index = node - leaves_;
  // Rounding at the top end can still step onto a zero leaf; walk back to a live one.
  while (index > 0 && nodes_[leaves_ + index] <= 0.0) --index;
  return index;
}

}  // namespace softarm::rl
