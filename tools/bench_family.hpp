#pragma once
// finesse-bench --untangle-family: ESEF on many tangles of the family
// (engine/tangle_family.hpp), each run until no triangle pair intersects or
// the step limit: the share resolved, the median and largest steps to clean,
// the wall time per step, and the share of steps in which the red count grew
// or a green vertex turned red (the theorem's conditions, thesis 4.4).
// A benchmark: it measures and prints; results in docs/benchmarks.md.

#include "tools/untangle_overrides.hpp"

#include <cstdint>
#include <vector>

namespace finesse::bench {

struct FamilyOptions {
    std::vector<uint64_t> seeds;  ///< family seeds, in the order run
    int32_t steps = 300;          ///< step limit per tangle
    int threads = 1;              ///< worker threads of each run
    /// A run still tangled after this much wall time, seconds, is cut and
    /// counted as not resolved; 0: no cut.
    double run_seconds = 0;
    UntangleOverrides esef;       ///< set on every run's scene
};

void untangle_family(const FamilyOptions& options);

} // namespace finesse::bench
