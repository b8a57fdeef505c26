#pragma once
// The whole intersection analysis of one mesh state (thesis Algorithm 1
// line 1): broad phase -> pair tests (in parallel, as the broad phase reports
// the pairs) -> paths and types -> coloring,
// each stage timed.
#include "dch/coloring.hpp"
#include "dch/intersection_paths.hpp"

#include <cstdint>

namespace finesse {

struct IntersectionAnalysisTimings {
    double broad_phase_ms = 0.0; ///< triangle boxes and their tree
    double pair_tests_ms = 0.0;  ///< the tree's collision (rtcCollide), each candidate tested as it is reported
    double paths_ms = 0.0;       ///< points, tracing, types
    double coloring_ms = 0.0;
};

struct IntersectionAnalysis {
    IntersectionPaths paths;
    Coloring coloring;
    int64_t candidate_pairs = 0; ///< pairs the broad phase passed to the exact tests
    IntersectionAnalysisTimings timings;
};

/// Analyzes `mesh` (with `topology` = Topology::build(mesh)), coloring with
/// `coloring`. Throws finesse::Error for a non-manifold mesh. Deterministic:
/// the same mesh gives the same result with any number of threads.
IntersectionAnalysis analyze_intersections(const Mesh& mesh, const Topology& topology,
                                           const ColoringOptions& coloring = {});

/// The same pairs found by testing every pair of triangles that shares no
/// edge (the brute-force oracle of the broad phase; quadratic).
PairIntersections intersect_all_triangle_pairs(const Mesh& mesh, const Topology& topology);

} // namespace finesse
