#pragma once
// finesse-bench --stress: the stability suite's cases (tools/stress_cases.hpp)
// as docs/benchmarks.md's table 20: each case, its settings, whether it
// stayed finite, its largest energy against its bound and its start, its
// largest vertex speed, and ms/step. A benchmark: it measures and prints;
// tests/engine/stress.cpp asserts on the same runs.

namespace finesse::bench {

struct StressOptions {
    int threads = 0;     ///< worker threads (0: all)
    bool quick = false;  ///< a few steps per case, for the test suite's smoke run
};

void stress(const StressOptions& options);

} // namespace finesse::bench
