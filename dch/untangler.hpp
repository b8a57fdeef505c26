#pragma once
// The seam every untangling method plugs into (ESEF, and the baselines the
// thesis compares it with: GIA, repulsive ICM, UIR). Each step the engine
// analyzes the intersections of the start-of-step positions, then calls the
// method once (the step graph's `dch_schedule` node, serial); what a method
// may do there is exactly:
//  - edit the uv rest shape (uv_current; ESEF's vertex pulls and shrinks),
//  - decide, through its pair policy, which pairs collision handling defends
//    and at which separation during this step (ESEF: m-CCH),
//  - change velocities before the force assembly (the baselines' force or
//    displacement responses, fitted to this force-based simulator),
//  - report its counters for stats.jsonl.
// Nothing else: positions, the solve and collision handling stay the
// engine's (docs/baselines.md).
#include "dch/intersection_analysis.hpp"
#include "dch/settings.hpp"
#include "geometry/mesh.hpp"
#include "geometry/topology.hpp"
#include "solver/pair_policy.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace finesse {

/// What the method sees in one step. World vertex, edge and triangle ids are
/// those of `mesh`: every cloth in one mesh, cloth 0 first (the collision
/// system's cloth numbering).
struct UntanglerInput {
    const Mesh& mesh;                      ///< x = start-of-step positions, uv_current = the previous edits
    const Topology& topology;              ///< of `mesh`
    const IntersectionAnalysis& analysis;  ///< of `mesh` at x
    std::span<const Vec3> v;               ///< start-of-step velocities, m/s, per world vertex
    std::span<const double> inverse_mass;  ///< 1/kg per world vertex; 0 for a pinned vertex
    double dt = 0.0;                       ///< s, > 0
};

/// What the method asks of the engine in one step.
struct UntanglerUpdate {
    /// Nothing to do this step (the engine counts a skip of `dch_schedule`);
    /// the pair policy must then be the conventional one's equal.
    bool skipped = false;
    /// (uv vertex, new uv_current), sorted by uv vertex, each at most once.
    std::vector<std::pair<int32_t, Vec2>> uv_edits;
    /// (world vertex, velocity change in m/s), sorted by vertex, each at most
    /// once, added to the start-of-step velocity before assembly. Pinned
    /// vertices (inverse mass 0) must not be listed.
    std::vector<std::pair<int32_t, Vec3>> velocity_changes;
};

/// A method's counters of one step, in a fixed order (stats.jsonl,
/// docs/stats.md).
struct UntanglerCounters {
    /// The JSON object under `dch` that holds them (e.g. "gia"); empty: they
    /// sit at the top level of `dch` (ESEF's, which predate this seam and
    /// which plots and scripts read there).
    std::string group;
    std::vector<std::pair<std::string, int64_t>> values;

    /// The value of `key`; throws finesse::Error if there is none.
    int64_t at(std::string_view key) const;
};

class Untangler {
public:
    virtual ~Untangler() = default;

    /// One step, after the analysis of the start-of-step positions. Also sets
    /// the pair policy for this step's collision handling.
    virtual UntanglerUpdate update(const UntanglerInput& input) = 0;

    /// The pair policy collision handling uses (owned by the method, valid
    /// while it lives; its ids are the cloths' concatenated numbering).
    virtual const PairPolicy& pair_policy() const = 0;

    /// The end positions the solve proposes for this step (the cloths'
    /// vertices first, in the pair policy's numbering), before this step's
    /// collision handling; for a policy that looks ahead. Ignored unless a
    /// method says otherwise.
    virtual void set_step_motion(std::span<const Vec3> /*x1*/) {}

    /// The counters of the last update (all zero when it was skipped).
    virtual UntanglerCounters counters() const = 0;

    /// Does the method claim that no green vertex turns red (ESEF: thesis
    /// 4.4's first part)? The engine then colors every step's outcome, counts
    /// the vertices that did turn red and asks guard() whether to redo the
    /// step (the step graph's `green_check` node).
    virtual bool checks_green() const { return false; }
    /// Does the pair policy of the last update defend every cloth-cloth
    /// pair at least as the conventional simulator does? Then a step that
    /// starts intersection-free ends so whenever its collision handling
    /// succeeds (thesis 2.4's premise), and the engine may skip the next
    /// step's intersection analysis. No, unless a method says so.
    virtual bool defends_every_pair() const { return false; }

    /// The outcome of this step's collision handling colors `turned_red`
    /// red (vertices green at the step's start; increasing, not empty) and
    /// has `red_growth` more red vertices than the start; `attempt` counts
    /// the redos asked for so far in this step, from 0. Returns the number of
    /// vertices whose pairs the pair policy now guards, for a redo of the
    /// step's collision handling from the solve's positions, or nullopt to
    /// accept the outcome as it is.
    virtual std::optional<int64_t> guard(std::span<const int32_t> /*turned_red*/, int64_t /*red_growth*/,
                                         int /*attempt*/)
    {
        return std::nullopt;
    }
};

/// What every method is built from.
struct UntanglerContext {
    const Mesh& mesh;          ///< every cloth in one mesh, at the cloths' uv_current; must outlive the method
    const Topology& topology;  ///< of `mesh`; must outlive the method
    double thickness = 0.0;    ///< the conventional cloth-cloth separation, metres (CollisionOptions::thickness)
    double dt = 0.0;           ///< s, > 0
};

/// The method `settings.method` names, or null for DchMethod::NONE.
std::unique_ptr<Untangler> make_untangler(const DchSettings& settings, const UntanglerContext& context);

} // namespace finesse
