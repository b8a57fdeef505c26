#pragma once
// finesse-bench --explain-stall: what holds an ESEF run that does not
// untangle. After the run (the demo scene of a seed, or a member of the
// tangle family), for the intersections left: their type, loop vertices
// and red vertices; at every elementary point (edge e through triangle t)
// the element pairs whose crossing would take it away (each end of e
// against t, e against each edge of t), with m-CCH's decision and the rule
// behind it next to the thesis's rule (red-red pairs cross); and ESEF's
// counters over the last steps (pulls, waits, rests, give-ups, holds).
// A diagnostic: it prints, it asserts nothing (docs/benchmarks.md).

#include "tools/untangle_overrides.hpp"

#include <cstdint>
#include <vector>

namespace finesse::bench {

struct StallOptions {
    std::vector<uint64_t> demo_seeds;    ///< seeds of the demo scene (`finesse-bench --untangle`'s)
    std::vector<uint64_t> family_seeds;  ///< members of the tangle family
    int32_t steps = 200;                 ///< steps run (fewer if the run is clean first)
    int32_t window = 50;                 ///< the last steps whose ESEF counters are summed
    int threads = 1;
    UntangleOverrides esef;              ///< set on every run's scene
};

void explain_stalls(const StallOptions& options);

} // namespace finesse::bench
