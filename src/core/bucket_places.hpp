// The middle of a stable counting sort done by several threads, each over one block of the
// items, the blocks in item order.
#pragma once

#include <cstddef>

namespace millsim {

// counts[t * buckets + b] is the number of thread t's items in bucket b. On return it is the
// place of thread t's first item in bucket b, and start[b] (buckets + 1 entries) is where
// bucket b begins. Within a bucket the threads' items follow in thread order, so placing each
// thread's items in its block's order gives the order of the serial stable sort.
template <class Count>
void places_from_thread_counts(Count* counts, std::size_t buckets, std::size_t threads,
                               Count* start) {
  Count running = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    start[b] = running;
    for (std::size_t t = 0; t < threads; ++t) {
      const Count count = counts[t * buckets + b];
      counts[t * buckets + b] = running;
      running += count;
    }
  }
  start[buckets] = running;
}

}  // namespace millsim
