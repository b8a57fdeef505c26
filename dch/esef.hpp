#pragma once
// ESEF, edge-shortening / epsilon-finessing (thesis chapter 4): each step,
// from the intersection analysis's coloring, shrink red* triangles and pull
// out-most red vertices in uv space, scheduled by Algorithm 2 (4.3), and
// revoke operations whose subjects no longer need them. Together with the
// m-CCH pair policy (dch/m_cch_policy.hpp) this peels the red region out to
// in until nothing is tangled.
//
// Seams (thesis 4.5, Appendix A): a subject whose world vertex has uv
// vertices in several panels is pulled in the panel of its target, and
// its copies in the other panels move with it (dch/seam_pull.hpp); each
// copy passes the TIT in its own uv. A pull of a dart's centre along one of
// its sewn legs moves the legs toward the centre instead (Appendix B). A
// subject that has no such plan (a bow-tie fan) is
// skipped and counted. When no out-most red vertex can be pulled and no
// operation is under way, the first such vertex's fan is made convex
// (Appendix C, dch/convexify.hpp) and its pull starts. A BLI gives no red vertices
// (dch/coloring.hpp), so ESEF leaves it alone and reports it.
#include "dch/intersection_analysis.hpp"
#include "dch/m_cch_policy.hpp"
#include "dch/seam_pull.hpp"
#include "dch/settings.hpp"
#include "dch/untangler.hpp"
#include "geometry/mesh.hpp"
#include "geometry/topology.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <utility>
#include <vector>

namespace finesse {

struct EsefOptions {
    /// uv shortening factor per step, in (0, 1) (thesis: 0.8 at dt = 0.02 s;
    /// see gamma_min in dch/settings.hpp).
    double gamma = 0.8;
    /// Smallest scale an operation reaches, in (0, 1]: a safety floor that is
    /// not in the thesis. Repeated pulls shrink a subject edge by gamma^k;
    /// below this fraction of its design length the rest triangles would be
    /// so thin that the membrane stiffness dominates the step, and the pull
    /// holds instead (0.8^18 ~ 0.018 is reached after 18 steps).
    double min_scale = 0.02;
    /// Steps an operation may hold (at `min_scale`, or because the world lags:
    /// `max_lag`) before it gives way: the thesis's theorem assumes the
    /// shortening is never hindered (its condition (i), 4.2.5); when it is
    /// (the subject pinned between other layers, or a red* triangle whose
    /// crossing cannot leave), the operation is revoked and its subjects rest
    /// for `rest_steps`, so that the operations waiting for its fan (Cases
    /// 1-3) get their turn.
    int patience = 6;
    /// Steps a given-up operation's subjects are left alone (long enough for
    /// the revoke to bring them home: log(min_scale) / log(gamma) steps).
    int rest_steps = 30;
    /// The world must keep up with the uv (thesis Appendix D: when the
    /// world "may not be able to catch up the uv-space deformation in the
    /// given time step, ... the out-date can accumulate ... to
    /// extraordinarily large forces"; the rate control is left to the
    /// implementation). The stretch along a subject's edge is its world
    /// distance to the target over their rest (uv) distance. An operation
    /// shortens further only while each subject's stretch is at most
    /// `max_lag` times what it was when the operation started (or 1, if that
    /// was below: a thrown sheet starts stretched); otherwise it holds its
    /// scale, and the hold counts toward `patience` as a hold at the floor
    /// does. So the stretch ESEF adds stays below max_lag / gamma, and with
    /// it the membrane energy it stores, however long collision handling
    /// keeps the subject back. At least 1; infinity turns the rule off.
    /// The default is the scene's (dch.max_lag).
    double max_lag = DchSettings{}.max_lag;
    /// The green guard (DchSettings::green_guard): when to redo a step's
    /// collision handling with the red-red pairs at the vertices its outcome
    /// turned red defended (guard()).
    GreenGuard green_guard = GreenGuard::OFF;
    /// m-CCH's fan rule (DchSettings::fan_rule).
    FanRule fan_rule = FanRule::STRICT;
};

/// What Algorithm 2 did in one step (stats.jsonl, docs/stats.md).
struct EsefReport {
    int64_t pulls = 0;          ///< out-most red vertices pulled (started or repeated)
    int64_t shrinks = 0;        ///< red* triangles shrunk (started or repeated)
    int64_t revokes = 0;        ///< uv vertices moved back toward their design uv
    int64_t tit_rejections = 0; ///< candidate targets that failed the TIT
    int64_t waits = 0;          ///< operations postponed: their fan was not at its design uv (Cases 1-3 of 4.3)
    int64_t no_target = 0;      ///< out-most red vertices with no TIT-passable green neighbour (4.3.1)
    int64_t seam_pulls = 0;     ///< of the pulls and shrinks, those whose subjects' copies in other panels moved with them (Appendix A; thesis Table 6.1's OnSeam-A)
    int64_t dart_pulls = 0;     ///< of the pulls, those of a dart's centre along its seam: the legs moved (Appendix B; Table 6.1's OnSeam-B)
    int64_t convexifications = 0; ///< fans made convex so that their stuck centre could be pulled (Appendix C)
    int64_t turned_green = 0;   ///< operations whose subject this step's coloring found green for the first time
    int64_t steps_to_green = 0; ///< their steps from the operation's start to then, summed (thesis Table 6.1's mean)
    int64_t seam_skips = 0;     ///< subjects on a seam with no plan (a bow-tie fan): not handled
    int64_t displaced = 0;      ///< uv vertices away from their design uv after the step
    int64_t bli_paths = 0;      ///< BLI paths, left for the BLI-Resolver
    int64_t gave_up = 0;        ///< operations revoked this step after `patience` steps at `min_scale`
    int64_t resting = 0;        ///< candidates skipped because their subject gave up recently
    int64_t lagging = 0;        ///< operations that held their scale: the world lags over `max_lag` behind the uv
};

class Esef {
public:
    Esef(const Mesh& mesh, const Topology& topology, const EsefOptions& options);

    /// One step of Algorithm 2 on `analysis` (of `mesh` at its current
    /// positions): returns the uv edits to make, (uv vertex, new uv_current),
    /// sorted by uv vertex. `mesh.uv_current` must hold the uv of the
    /// previous edits.
    std::vector<std::pair<int32_t, Vec2>> update_uv(const Mesh& mesh, const IntersectionAnalysis& analysis,
                                                    EsefReport& report);

    /// True when no operation is active: every uv vertex is at its design uv.
    bool idle() const { return active_.empty(); }

private:
    struct Operation {
        int32_t target = -1; ///< uv vertex the subject moves toward
        double scale = 1.0;  ///< subject's distance to the target over its design distance
        int held = 0;        ///< steps held (at min_scale, or lagging)
        bool given_up = false; ///< hindered: only revoked from now on
        double start_stretch = 1.0; ///< world distance to the target over the design distance, at the start
        std::vector<CompanionMove> companions; ///< the subject's copies in other panels (or a dart's legs), moving with it
        bool subject_stays = false; ///< a dart's centre (Appendix B): only its legs move
        int64_t started = 0;        ///< the step it started
        bool greened = false;       ///< its subject has been found green since
    };
    /// How a pull moves: its companions, and whether the subject stays.
    struct Plan {
        std::vector<CompanionMove> companions;
        bool subject_stays = false;
    };

    /// The uv vertices of world vertex v (one, or one per panel on a seam).
    std::span<const int32_t> copies(int32_t v) const;
    /// Is any of `subjects`, their uv neighbours or their copies in other
    /// panels under an operation (as a subject or a companion)?
    bool fan_displaced(std::initializer_list<int32_t> subjects) const;
    /// May `subject` start an operation (no copy of it has given up within
    /// rest_steps)?
    bool rested(int32_t subject) const;
    /// The copies of `subject` that move with its pull toward `target`, each
    /// passing the TIT in its own uv; std::nullopt if there is no pull across
    /// panels (`seam_skip` set) or a copy fails the TIT.
    std::optional<std::vector<CompanionMove>> companions_for(const Mesh& mesh, int32_t subject, int32_t target,
                                                             bool& seam_skip) const;
    /// Does every companion pass the TIT in its own uv, moved all the way
    /// (triangles holding `collapsing_with`, a dart's centre, collapse by
    /// construction)?
    bool companions_pass_tit(const Mesh& mesh, const std::vector<CompanionMove>& companions,
                             int32_t collapsing_with = -1) const;
    /// An out-most red vertex's pull toward `target`, TIT included: along a
    /// dart's seam, the legs toward the centre (Appendix B); otherwise the
    /// subject toward the target with its copies (Appendix A).
    std::optional<Plan> pull_plan(const Mesh& mesh, int32_t subject, int32_t target, bool& seam_skip) const;
    /// Appendix C for out-most red vertex `subject` (a single uv vertex with
    /// a closed fan): its fan made convex, the moved vertices' triangles
    /// kept in orientation, and the nearest green neighbour that then passes
    /// the TIT. std::nullopt when there is none. Returns (target, plan).
    std::optional<std::pair<int32_t, Plan>> convexified_pull(const Mesh& mesh, int32_t subject,
                                                             const std::function<bool(int32_t)>& green) const;

    /// Lines 16-22 of Algorithm 2: every operation not in `applied` is
    /// revoked one step; returns every displaced uv vertex's position (the
    /// subjects' and their companions'), sorted by uv vertex.
    std::vector<std::pair<int32_t, Vec2>> revoke_and_place(const Mesh& mesh, const std::set<int32_t>& applied,
                                                           EsefReport& report);

    class Round;  // one step of Algorithm 2 (esef.cpp)

    const Topology& topology_;
    EsefOptions options_;
    std::vector<std::vector<int32_t>> uv_vertex_triangles_;
    std::map<int32_t, Operation> active_; ///< by subject uv vertex
    std::map<int32_t, int32_t> companion_of_; ///< companion uv vertex -> the subject whose operation moves it
    std::map<int32_t, int64_t> resting_;  ///< subject uv vertex -> step it may start again
    /// subject uv vertex -> the operations on it that gave way: it starts
    /// its next one toward its next TIT-passing target (Esef::update)
    std::map<int32_t, int32_t> give_ups_;
    int64_t step_ = 0;
};

/// ESEF behind the untangling seam (dch/untangler.hpp): Algorithm 2's uv
/// edits and the m-CCH pair policy; no velocity changes. Its counters are
/// EsefReport's, at the top level of stats.jsonl's `dch` object.
class EsefUntangler : public Untangler {
public:
    /// `red_green_separation` is eps_RG in metres; `green_separation` the
    /// conventional thickness, metres.
    EsefUntangler(const Mesh& mesh, const Topology& topology, const EsefOptions& options, double green_separation,
                  double red_green_separation);

    /// Hands the coloring to m-CCH, then runs Algorithm 2, unless nothing
    /// intersects and every uv vertex is at its design uv (skipped).
    UntanglerUpdate update(const UntanglerInput& input) override;
    const PairPolicy& pair_policy() const override { return policy_; }
    /// Hands the solve's end positions to m-CCH (its predicted fan rule).
    void set_step_motion(std::span<const Vec3> x1) override { policy_.set_end_positions(x1); }
    UntanglerCounters counters() const override;
    bool checks_green() const override { return true; }
    /// m-CCH with no red vertex.
    bool defends_every_pair() const override { return policy_.all_green(); }
    /// As EsefOptions::green_guard asks: guards the red-red pairs at
    /// `turned_red` (attempt 0), then within one ring of them (1), then every
    /// red-red pair (2: no pair crosses, so no intersection changes and
    /// nothing turns red); then accepts.
    std::optional<int64_t> guard(std::span<const int32_t> turned_red, int64_t red_growth, int attempt) override;

    const EsefReport& report() const { return report_; }

private:
    Esef esef_;
    MCchPolicy policy_;
    EsefReport report_;
    GreenGuard green_guard_;
};

} // namespace finesse
