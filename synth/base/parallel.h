// The only header that includes TBB. Everything parallel in Backlot goes through
// here so that one thread cap governs our code and Debian's Embree (which runs
// its BVH builds on the same TBB arena).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

namespace synth {

/// Cap the worker threads for the whole process (0 = all cores). Call once, early.
void set_thread_count(int threads);
/// The current cap (>= 1).
int thread_count();

/// Run body(begin_i, end_i) over [begin, end) in chunks of about `grain` items.
/// The split never influences results: callers write disjoint outputs.
void parallel_for(int64_t begin, int64_t end, int64_t grain, const std::function<void(int64_t, int64_t)>& body);

}  // namespace synth
