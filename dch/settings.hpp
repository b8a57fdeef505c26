#pragma once
// Discrete collision handling (untangling) settings of a scene.

#include <optional>
#include <string>

namespace finesse {

/// Which untangling method runs each step.
enum class DchMethod {
    NONE,  ///< conventional simulator: no untangling
    ESEF,  ///< edge-shortening / epsilon-finessing (thesis chapter 4)
    GIA,   ///< Baraff, Witkin and Kass 2003's global intersection analysis (a baseline; docs/baselines.md)
    ICM,   ///< repulsive ICM: Volino and Magnenat-Thalmann 2006 with Ye and Zhao 2012's direction (a baseline)
    UIR,   ///< Ye et al. 2017's unified intersection resolver (a baseline; docs/baselines.md)
};

/// Every method, in the order `finesse compare` puts its columns: the
/// conventional simulator, the baselines, ESEF.
inline constexpr DchMethod DCH_METHODS[] = {DchMethod::NONE, DchMethod::GIA, DchMethod::ICM, DchMethod::UIR,
                                            DchMethod::ESEF};

/// What ESEF's green check does when a step's outcome turns green vertices
/// red (docs/scene-format.md#dch).
enum class GreenGuard {
    OFF,       ///< count them (dch.green_check.turned_red), accept the step
    COUNT,     ///< redo the step's collision handling when the red count would grow
    VERTICES,  ///< redo it whenever a green vertex would turn red
};

/// m-CCH's fan rule (dch/m_cch_policy.hpp): which red-red pairs inside a
/// green vertex's fan it defends.
enum class FanRule {
    STRICT,     ///< every one
    PREDICTED,  ///< all but the finesse pairs whose crossing, at the solve's end positions, leaves the green vertex out of the intersection
};

/// "strict", "predicted".
const char* to_string(FanRule rule);
/// Parses a fan rule name; throws finesse::Error listing the known names.
FanRule parse_fan_rule(const std::string& name);

/// "off", "count", "vertices".
const char* to_string(GreenGuard guard);
/// Parses a guard name; throws finesse::Error listing the known names.
GreenGuard parse_green_guard(const std::string& name);

/// "none", "esef", "gia", "icm", "uir".
const char* to_string(DchMethod method);
/// Parses a method name; throws finesse::Error listing the known names.
DchMethod parse_dch_method(const std::string& name);

/// gamma_min(dt) = 0.8^(dt / 0.02 s), thesis Appendix D eq. (D.1): the
/// smallest uv shortening factor per step that is still stable; 0.8 at the
/// thesis's dt = 0.02 s. `dt` in seconds, > 0.
double gamma_min(double dt);

struct DchSettings {
    DchMethod method = DchMethod::NONE;
    /// uv shortening factor per step, in (0, 1). Unset: gamma_min(dt).
    std::optional<double> gamma;
    /// Red-green separation eps_RG as a fraction of the mean edge length
    /// (thesis 4.2.3 and Appendix D: 0.1).
    double eps_rg_relative = 0.1;
    /// CCD round-off tolerance eps_CCD, metres (thesis 4.2.3: 1e-6).
    double eps_ccd = 1e-6;
    /// ESEF only: when to redo a step's collision handling with more red-red
    /// pairs defended, so that the red count never grows (COUNT) or no green
    /// vertex ever turns red (VERTICES): thesis 4.4's first part, enforced.
    GreenGuard green_guard = GreenGuard::OFF;
    /// ESEF only: m-CCH's fan rule. PREDICTED needs the green guard at
    /// VERTICES to keep green vertices green (docs/scene-format.md#dch).
    FanRule fan_rule = FanRule::STRICT;
    /// ESEF only: an operation shortens further only while the stretch of
    /// each subject's edge to its target (world distance over rest distance)
    /// is at most this many times the stretch at the operation's start
    /// (EsefOptions::max_lag). At least 1.
    double max_lag = 2.0;
    /// ESEF only: color LL corridors red (dch/coloring.hpp), so that an LL
    /// whose loop vertices lie apart over green cloth can close.
    bool ll_corridors = true;
    /// ESEF only: while an intersection other than a BLI has loop vertices,
    /// the hinges within loop_bending_rings triangle rings of them bend with
    /// this many times the material's stiffness, which opens the folds that
    /// hold an LL between neighbouring loop vertices shut (after thesis 5.3's
    /// boost around a BLI's loop vertex; docs/benchmarks.md, "The loop
    /// bending", measured 10 against 100 and the rings). 1: no boost.
    double loop_bending = 10.0;
    /// The triangle rings around each loop vertex whose hinges loop_bending
    /// boosts (1: the hinges of the vertex's own triangles). At least 1.
    int32_t loop_bending_rings = 3;
    /// While the untangling stalls, the boost grows: after every
    /// loop_bending_patience steps in which no step's analysis found fewer
    /// intersecting pairs than all before it, the factor is multiplied by
    /// loop_bending_growth, up to loop_bending_max; a new fewest count
    /// brings it back to loop_bending (dch/loop_bending.hpp,
    /// LoopBendingSchedule; docs/benchmarks.md, "The loop bending grows
    /// while a tangle stalls"). growth 1: the boost stays loop_bending.
    double loop_bending_growth = 10.0;
    int32_t loop_bending_patience = 20;
    double loop_bending_max = 1000.0;
    /// The intersection analysis is skipped on a step whose start is proven
    /// intersection-free (the last analysis found nothing and every step
    /// since ended cleanly), but still runs at least once in every this many
    /// steps, a safety net. 1: it runs every step.
    int32_t analysis_every = 25;

    /// The gamma in force at time step `dt`.
    double effective_gamma(double dt) const { return gamma ? *gamma : gamma_min(dt); }
};

} // namespace finesse
