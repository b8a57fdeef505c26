#pragma once
// finesse-bench --untangle-family: ESEF on many tangles of the family
// (engine/tangle_family.hpp), each run until no triangle pair intersects or
// the step limit: the share resolved, the median and largest steps to clean,
// the wall time per step, and the share of steps in which the red count grew
// or a green vertex turned red (the theorem's conditions, thesis 4.4).
// A benchmark: it measures and prints; results in docs/benchmarks.md.

#include "dch/settings.hpp"
#include "tools/tangled_steps.hpp"

#include <cstdint>
#include <vector>

namespace finesse::bench {

struct FamilyOptions {
    std::vector<uint64_t> seeds;  ///< family seeds, in the order run
    int32_t steps = 300;          ///< step limit per tangle
    int threads = 1;              ///< worker threads of each run
    FanRule fan_rule = FanRule::STRICT;        ///< ESEF's dch.fan_rule in every run
    GreenGuard green_guard = GreenGuard::OFF;  ///< and its dch.green_guard
    TangledSteps tangled;                      ///< and the collision stages of its tangled steps
};

void untangle_family(const FamilyOptions& options);

} // namespace finesse::bench
