#pragma once
// A loop over a list of pairs cut into contiguous shares, one per thread, that sums each slot's
// terms in list order, as one thread would: a share adds its terms on the slots it is the first
// share to touch straight in and defers the others, which are added after the loop, share by
// share. The sums, and so the bits, do not depend on the thread count.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "hopperdem/parallel/threads.hpp"

namespace hopperdem {

// Which share first touches each slot, kept until the list's revision changes.
class FirstShares {
public:
  // For `pairs` (each naming its slots .i and .j) over `slots` slots, cut into `threads`
  // shares as the loop cuts them: share t takes entries [pairs t / threads, pairs (t + 1) / threads).
  template <class Pair>
  void update(const std::vector<Pair>& pairs, std::size_t slots, int threads, std::uint64_t revision) {
    if (revision_ == revision && first_.size() == slots) return;
    first_.assign(slots, std::numeric_limits<std::uint16_t>::max());
    const std::size_t count = pairs.size();
#pragma omp parallel num_threads(threads)
    {
      const auto t = static_cast<std::uint16_t>(thread_index());
      auto claim = [&](std::uint32_t slot) {  // the lowest share wins
        std::atomic_ref<std::uint16_t> first(first_[slot]);
        std::uint16_t seen = first.load(std::memory_order_relaxed);
        while (t < seen && !first.compare_exchange_weak(seen, t, std::memory_order_relaxed)) {
        }
      };
      for (std::size_t k = count * t / threads; k < count * (t + 1) / threads; ++k) {
        claim(pairs[k].i);
        claim(pairs[k].j);
      }
    }
    revision_ = revision;
  }
  const std::uint16_t* data() const { return first_.data(); }

private:
  std::vector<std::uint16_t> first_;
  std::uint64_t revision_ = ~std::uint64_t{0};
};

// Inside the loop's parallel region, after a barrier: thread t of `threads` adds the deferred
// terms (.slot, .force, .torque) of every later share on its own range of the `slots` slots, in
// share order.
template <class Term, class Force, class Torque>
void add_deferred_in_share_order(const std::vector<std::vector<Term>>& deferred, Force* force, Torque* torque,
                                 std::size_t slots, int t, int threads) {
  const std::size_t low = slots * t / threads, high = slots * (t + 1) / threads;
  for (int u = 1; u < threads; ++u)
    for (const auto& term : deferred[u])
      if (term.slot >= low && term.slot < high) {
        force[term.slot] += term.force;
        torque[term.slot] += term.torque;
      }
}

}  // namespace hopperdem
