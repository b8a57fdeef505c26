#pragma once
// `finesse compare`: every untangling method on every comparison case, from
// the same initial state, for up to a step limit (the thesis's Tables 2.4,
// 2.5 and its chapter 6 comparisons with "SIM-PREV", reproduced on this
// simulator; docs/baselines.md, docs/benchmarks.md).

#include "dch/settings.hpp"
#include "engine/scene.hpp"
#include "tools/tangled_steps.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace finesse {

/// A scene to untangle: one cloth, zero gravity, a few vertices held; its
/// DCH method is set per run.
struct ComparisonCase {
    std::string name;         ///< e.g. "closed", "exploded-6.3" (the command's --cases names)
    std::string description;  ///< one line, for the table
    Scene scene;
};

struct ComparisonCaseOptions {
    int32_t n = 8;      ///< cells per side of the rudimentary tangles (thesis 6.2); even, >= 8
    uint64_t seed = 1;  ///< of the exploded handkerchiefs
    /// ESEF's settings in every case (the other methods ignore them).
    FanRule fan_rule = DchSettings{}.fan_rule;
    GreenGuard green_guard = DchSettings{}.green_guard;
    /// The collision stages of the tangled steps, for every method.
    TangledSteps tangled = {};
};

/// The built-in cases in table order: the seven rudimentary tangles of
/// thesis 6.2 ("closed", "cross", "eight", "ll", "bibi", "bbii", "bli"; n x n
/// cells, vertices 0 and n held), the exploded handkerchief of thesis 6.3
/// ("exploded-6.3": `finesse demo`'s scene) and of 6.8 ("exploded-6.8": every
/// vertex thrown but the two top corners, which are held), and two
/// two-handkerchief variants: "two-crossing" (one sheet straight through the
/// other at 80 degrees: a straight, near-orthogonal path from boundary to
/// boundary, thesis 3.2.1's degenerate case for repulsive ICM) and
/// "two-exploded" (two handkerchiefs thrown into one ball, layered garments
/// tangled into each other).
std::vector<ComparisonCase> comparison_cases(const ComparisonCaseOptions& options = {});

/// One method on one case.
struct ComparisonRun {
    /// Intersecting triangle pairs after k steps, k = 0 .. steps taken (the
    /// exact analysis of the cloth's positions; the run stops at the first 0).
    std::vector<int64_t> pairs;
    /// Steps taken when no triangle pair intersected any more, if that
    /// happened within the limit (0: the case starts clean).
    std::optional<int32_t> clean_after;
    /// Intersections left in the last state, by type ("CLOSED", ...; types
    /// with none left out).
    std::map<std::string, int64_t> types_left;
    /// The simulator's error when the run stopped on one (then `pairs` ends
    /// at the last state reached); empty otherwise.
    std::string failure;
    /// The run was stopped by its wall-time budget before it was clean or
    /// reached the step limit (`pairs` ends at the last step it took).
    bool cut_off = false;
    double seconds = 0.0;  ///< wall time of the run
    /// The method's counters (stats.jsonl's, e.g. ESEF's pulls), summed over
    /// the run's steps.
    std::map<std::string, int64_t> counters;
};

/// Thesis Table 6.1's row of an ESEF run (from its summed counters): edge
/// shortenings by type (a pull or a shrink, each step it runs), OffSeam,
/// OnSeam-A (across panels) and OnSeam-B (a dart), their shares, and the
/// mean steps from an operation's start to its subject turning green
/// (null when none did). Empty for a run without ESEF's counters.
nlohmann::json operations_json(const ComparisonRun& run);

/// Steps `c` with `method` until no triangle pair intersects, `step_limit`
/// steps, or, when `seconds_limit` > 0, the first step that ends after that
/// much wall time. Deterministic: the same pairs with any number of threads
/// (up to where a wall-time cut-off falls).
ComparisonRun run_comparison_case(const ComparisonCase& c, DchMethod method, int32_t step_limit,
                                  double seconds_limit = 0.0);

struct Comparison {
    int32_t step_limit = 0;
    double seconds_limit = 0.0;  ///< per run; 0: none
    std::vector<ComparisonCase> cases;
    std::vector<DchMethod> methods;
    std::vector<ComparisonRun> runs;  ///< case-major: runs[c * methods.size() + m]

    const ComparisonRun& run(std::size_t case_index, std::size_t method_index) const
    {
        return runs.at(case_index * methods.size() + method_index);
    }
};

/// Called once per finished run (from any thread, one call at a time).
using ComparisonProgress = std::function<void(const ComparisonCase&, DchMethod, const ComparisonRun&)>;

/// Every method on every case, the runs side by side on the worker threads;
/// each result is that of run_comparison_case alone.
Comparison run_comparison(std::vector<ComparisonCase> cases, std::vector<DchMethod> methods, int32_t step_limit,
                          double seconds_limit = 0.0, const ComparisonProgress& progress = {});

/// A run's table cell: "12" (steps to no intersecting pair), "unresolved
/// after 1000: 4 pairs (LL 2, BLI 1)", "cut off after 300 s at step 37: 4
/// pairs (...)", or "failed at step 37 with 4 pairs (...): <error>".
std::string comparison_cell(const ComparisonRun& run, int32_t step_limit, double seconds_limit = 0.0);

/// The table as Markdown: rows the cases, columns the methods, then the
/// cases' descriptions and each run's wall time.
std::string comparison_markdown(const Comparison& comparison);

/// The whole comparison as JSON (docs/cli.md#compare): the limit, and per
/// case and method the cell, clean_after (or null), the pairs over steps,
/// the types left, the failure, whether it was cut off and the wall time.
nlohmann::json comparison_json(const Comparison& comparison);

} // namespace finesse
