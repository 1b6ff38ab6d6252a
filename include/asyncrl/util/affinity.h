// CPU affinity: which cores a thread may run on.
#pragma once

#include <vector>

namespace asyncrl {

// The cores the calling thread may run on (its affinity mask), ascending; empty if the mask
// cannot be read. Threads it starts inherit the mask.
std::vector<int> ThreadCores();

}  // namespace asyncrl
