#include "tools/bench_stress.hpp"

#include "tools/stress_cases.hpp"

#include <cstdio>

namespace finesse::bench {

void stress(const StressOptions& options)
{
    std::printf("\n## Stability under stress\n\n");
    std::fflush(stdout);
    std::vector<stress::StressCase> cases = stress::stress_cases(options.quick);
    std::vector<stress::StressRun> linearised, newton;
    for (const stress::StressCase& c : cases) {
        std::fprintf(stderr, "finesse-bench: stress: %s\n", c.name.c_str());
        linearised.push_back(stress::run_stress_case(c, 1, options.threads));
        newton.push_back(stress::run_stress_case(c, stress::NEWTON_ITERATIONS, options.threads));
    }
    std::printf("%s", stress::stress_table(cases, linearised, newton).c_str());
    std::fflush(stdout);
}

} // namespace finesse::bench
