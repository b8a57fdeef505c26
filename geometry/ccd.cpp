#include "geometry/ccd.hpp"

#include "geometry/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <vector>

namespace finesse {
namespace {

// Method: inclusion-based root finding (Wang, Ferguson, Schneider, Jiang,
// Attene and Panozzo 2021, "A Large Scale Benchmark and an Inclusion-Based
// Algorithm for Continuous Collision Detection", sections 4-5), written from
// the paper. The gap function F(t, u, v) (vertex minus triangle point, or
// point on edge a minus point on edge b) is affine in each of t, u and v
// separately, so over a box of parameters each coordinate of F takes its
// extremes at the box's 8 corners. A box whose corner values, widened by
// their rounding error, keep the gap farther than eta from 0 (in the
// Euclidean norm, bounded below coordinate by coordinate) holds no contact
// and is dropped; the others are split (earliest t first,
// along the parameter the gap changes most with),
// until one is narrower than the parameter tolerance or maps to gap values
// narrower than the distance tolerance (reported, at its smallest t), or
// none is left (no contact).

/// Rounding bound of one computed coordinate of F at a corner whose t, u, v
/// are exact: each corner value is p0 + t (p1 - p0) per point (error at most
/// 7 u M), two differences of such points scaled by a weight in [0, 1], and
/// three sums; carried through, the error is at most 62 u M, with u = 2^-53
/// and M the largest coordinate magnitude of the 8 input points. The factor
/// 128 doubles that bound for safety.
constexpr double ROUNDING_FACTOR = 128.0 * std::numeric_limits<double>::epsilon() / 2.0;

struct Box {
    std::array<double, 3> lo, hi;  // t, u, v
};

struct Earlier {
    bool operator()(const Box& a, const Box& b) const
    {
        // Min-heap on t_lo; ties broken by the other bounds, so the order
        // never depends on anything but the inputs.
        if (a.lo[0] != b.lo[0]) return a.lo[0] > b.lo[0];
        if (a.lo[1] != b.lo[1]) return a.lo[1] > b.lo[1];
        return a.lo[2] > b.lo[2];
    }
};

template <class Gap>
CcdResult inclusion_ccd(const std::array<Vec3, 8>& points, bool triangle_domain, const Gap& gap,
                        const CcdOptions& options)
{
    if (!(options.eta >= 0) || !std::isfinite(options.eta)) throw Error("ccd: eta must be a finite number >= 0");
    if (!(options.parameter_tolerance > 0)) throw Error("ccd: parameter_tolerance must be > 0");
    if (!(options.distance_tolerance >= 0)) throw Error("ccd: distance_tolerance must be >= 0");
    double magnitude = 0;
    for (const Vec3& p : points) {
        if (!p.allFinite()) throw Error("ccd: positions must be finite");
        magnitude = std::max(magnitude, p.cwiseAbs().maxCoeff());
    }
    const double rounding = ROUNDING_FACTOR * magnitude + std::numeric_limits<double>::denorm_min();
    const double eta_squared = options.eta * options.eta;

    CcdResult result;
    std::priority_queue<Box, std::vector<Box>, Earlier> open;
    open.push(Box{{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}});
    while (!open.empty()) {
        const Box box = open.top();
        open.pop();
        if (result.boxes++ >= options.max_boxes) {
            result.hit = true;
            result.toi = box.lo[0];
            result.budget_exhausted = true;
            return result;
        }
        // Outside the triangle (u + v > 1 everywhere in the box).
        if (triangle_domain && box.lo[1] + box.lo[2] > 1.0) continue;

        std::array<Vec3, 8> f;
        Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
        for (int corner = 0; corner < 8; ++corner) {
            const double t = corner & 1 ? box.hi[0] : box.lo[0];
            const double u = corner & 2 ? box.hi[1] : box.lo[1];
            const double v = corner & 4 ? box.hi[2] : box.lo[2];
            f[corner] = gap(t, u, v);
            lo = lo.cwiseMin(f[corner]);
            hi = hi.cwiseMax(f[corner]);
        }
        // The gap's Euclidean norm over the box is at least the norm of each
        // coordinate's distance from 0 (0 where the interval, widened by its
        // rounding error, holds 0). A box that stays farther than eta holds
        // no contact. (Testing each coordinate against eta alone would be the
        // infinity norm: a pair resting between eta and sqrt(3) eta apart
        // would then be reported at t = 0 however it moved.) The distances
        // are shrunk by a few ulps so that their rounded squares never
        // overestimate.
        double below = 0;
        for (int k = 0; k < 3; ++k) {
            const double d = lo[k] - rounding > 0.0 ? lo[k] - rounding : (hi[k] + rounding < 0.0 ? -(hi[k] + rounding) : 0.0);
            const double shrunk = d * (1.0 - 8.0 * std::numeric_limits<double>::epsilon());
            below += shrunk * shrunk;
        }
        if (below > eta_squared) continue;

        // May hold a contact: report it if small enough, else split the side
        // along which the gap changes most (not the widest: along a sliver
        // triangle's short direction the gap hardly changes, and splitting it
        // would only multiply boxes).
        int split = -1;
        double most = -1;
        for (int k = 0; k < 3; ++k) {
            if (box.hi[k] - box.lo[k] <= options.parameter_tolerance) continue;
            double change = 0;
            for (int corner = 0; corner < 8; ++corner)
                if (!(corner & (1 << k)))
                    change = std::max(change, (f[corner] - f[corner | (1 << k)]).cwiseAbs().maxCoeff());
            if (change > most) {
                most = change;
                split = k;
            }
        }
        if (split < 0 || (hi - lo).maxCoeff() <= options.distance_tolerance) {
            result.hit = true;
            result.toi = box.lo[0];
            return result;
        }
        const double mid = 0.5 * (box.lo[split] + box.hi[split]);  // exact: halving a dyadic interval
        Box left = box, right = box;
        left.hi[split] = mid;
        right.lo[split] = mid;
        open.push(left);
        open.push(right);
    }
    return result;
}

/// Point at time t of a vertex moving from x0 to x1.
inline Vec3 at(const Vec3& x0, const Vec3& x1, double t) { return x0 + t * (x1 - x0); }

} // namespace

CcdResult vertex_face_ccd(const Vec3& p_t0, const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& p_t1,
                          const Vec3& a_t1, const Vec3& b_t1, const Vec3& c_t1, const CcdOptions& options)
{
    const std::array<Vec3, 8> points{p_t0, a_t0, b_t0, c_t0, p_t1, a_t1, b_t1, c_t1};
    return inclusion_ccd(points, /*triangle_domain=*/true, [&](double t, double u, double v) -> Vec3 {
        const Vec3 p = at(p_t0, p_t1, t), a = at(a_t0, a_t1, t), b = at(b_t0, b_t1, t), c = at(c_t0, c_t1, t);
        return (p - a) - u * (b - a) - v * (c - a);
    }, options);
}

CcdResult edge_edge_ccd(const Vec3& a0_t0, const Vec3& a1_t0, const Vec3& b0_t0, const Vec3& b1_t0, const Vec3& a0_t1,
                        const Vec3& a1_t1, const Vec3& b0_t1, const Vec3& b1_t1, const CcdOptions& options)
{
    const std::array<Vec3, 8> points{a0_t0, a1_t0, b0_t0, b1_t0, a0_t1, a1_t1, b0_t1, b1_t1};
    return inclusion_ccd(points, /*triangle_domain=*/false, [&](double t, double u, double v) -> Vec3 {
        const Vec3 a0 = at(a0_t0, a0_t1, t), a1 = at(a1_t0, a1_t1, t);
        const Vec3 b0 = at(b0_t0, b0_t1, t), b1 = at(b1_t0, b1_t1, t);
        return (a0 + u * (a1 - a0)) - (b0 + v * (b1 - b0));
    }, options);
}

} // namespace finesse
