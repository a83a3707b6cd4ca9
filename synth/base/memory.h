// Large float buffers: ask for transparent huge pages before the first touch,
// so filling a 100 MB cache costs a few hundred page faults, not 30,000.
#pragma once

#include <cstddef>
#include <vector>

namespace synth {

/// Resize `v` to `n` zeroed floats, backed by huge pages where the kernel allows.
void resize_large(std::vector<float>& v, size_t n);

}  // namespace synth
