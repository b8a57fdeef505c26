#include "geometry/ccd.hpp"

#include "geometry/distance.hpp"
#include "geometry/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace finesse {
namespace {

// Method: inclusion-based root finding (Wang, Ferguson, Schneider, Jiang,
// Attene and Panozzo 2021, "A Large Scale Benchmark and an Inclusion-Based
// Algorithm for Continuous Collision Detection", sections 4-5), written from
// the paper, with a different order of subdivision (see docs/ccd.md).
//
// The gap F(t, w) (vertex minus triangle point, or point on edge a minus
// point on edge b) at parameters w = (u, v) is affine in t for fixed w and
// affine in w for fixed t. So over an element [t_lo, t_hi] x W, W a triangle
// (vertex-face) or a rectangle (edge-edge) of parameters, F is a convex
// combination of its values at the element's corners, and the image lies in
// the convex hull of those 6 or 8 values. An element is dropped only when a
// direction separates that hull, widened by its rounding error, from the
// ball of radius eta around 0.
//
// Order: elements are taken depth first, earlier time first. While an
// element is wider in t than the time tolerance it keeps the whole of W and
// is split in t only; thinner elements (a thin slab) are split in w only. So
// every open element starts no earlier than the one being looked at, and its
// t_lo is a lower bound on the first contact. (Splitting w before t, as the
// first version did, left every box along a curve of contacts, e.g. two
// parallel edges meeting along a segment, with the same t_lo: the
// earliest-t-first order then had to refine all of them before any could be
// reported, 1e6 boxes per query.)

/// Unit roundoff of double.
constexpr double UNIT_ROUNDOFF = std::numeric_limits<double>::epsilon() / 2;

/// Rounding bound of one computed coordinate of F, in units of u M (u the
/// unit roundoff, M the largest coordinate magnitude of the 8 input points),
/// for exact t, u, v in [0, 1] with u + v <= 1 for a triangle. Each point is
/// x0 + t fl(x1 - x0) (error 5 u M); an edge vector or vertex offset is a
/// difference of two (12 u M, magnitude 2 M); scaled by a parameter (14 u M);
/// summed in the gap's two or three terms: at most 44 u M, plus O(u^2 M).
/// 128 is about three times that, for safety.
constexpr double GAP_ROUNDING_FACTOR = 128 * UNIT_ROUNDOFF;

/// A computed dot product of three terms errs by at most gamma_3 < 4 u of the
/// sum of the terms' magnitudes (Higham, "Accuracy and Stability of Numerical
/// Algorithms", 2002, eq. 3.5).
constexpr double DOT_ROUNDING_FACTOR = 4 * UNIT_ROUNDOFF;

/// A separation margin (a rounding bound plus eta times a direction's length)
/// is computed with a few roundings of positive terms, each at most u
/// relative; widening it by 16 u covers them.
constexpr double MARGIN_WIDENING = 1 + 16 * UNIT_ROUNDOFF;

/// Smallest time tolerance: near t = 1, a slab narrower than the spacing of
/// doubles (epsilon) cannot be halved exactly.
constexpr double MIN_TIME_TOLERANCE = std::numeric_limits<double>::epsilon();

/// Absolute slack for products that underflow (each errs by at most half the
/// smallest subnormal).
constexpr double UNDERFLOW_SLACK = 4 * std::numeric_limits<double>::denorm_min();

/// The positions of the 4 points at time t, each x0 + t (x1 - x0) with the
/// displacement rounded once (the rounding bound above assumes exactly this).
struct Motion {
    std::array<Vec3, 4> start, displacement;

    std::array<Vec3, 4> at(double t) const
    {
        return {start[0] + t * displacement[0], start[1] + t * displacement[1], start[2] + t * displacement[2],
                start[3] + t * displacement[3]};
    }
};

/// One element of the search: times [t_lo, t_hi] and the parameter polygon
/// with corners w[j], with the gap at every (t_lo, w[j]) and (t_hi, w[j]).
template <int CORNERS>
struct Element {
    double t_lo, t_hi;
    std::array<Vec2, CORNERS> w;
    std::array<Vec3, CORNERS> f_lo, f_hi;
};

/// Vertex p against triangle (a, b, c): F = (p - a) - u (b - a) - v (c - a),
/// over the parameter triangle (0, 0), (1, 0), (0, 1). Points: p, a, b, c.
struct VertexFace {
    static constexpr int CORNERS = 3;
    static std::array<Vec2, 3> root() { return {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)}; }

    static Vec3 gap(const std::array<Vec3, 4>& x, const Vec2& w)
    {
        return ((x[0] - x[1]) - w[0] * (x[2] - x[1])) - w[1] * (x[3] - x[1]);
    }
    static double squared_distance(const std::array<Vec3, 4>& x)
    {
        return point_triangle_distance(x[0], x[1], x[2], x[3]).squared_distance;
    }
    /// Candidate separating directions beyond the axes: the image triangle's
    /// normal, its in-plane edge normals, and the gap at the centre both as
    /// it is and with its component along the longest image edge removed
    /// (the normal vanishes for a degenerate triangle).
    static int directions(const Element<3>& e, const Vec3& centre, std::array<Vec3, 7>& d)
    {
        const Vec3 e1 = (e.f_lo[1] - e.f_lo[0]) + (e.f_hi[1] - e.f_hi[0]);
        const Vec3 e2 = (e.f_lo[2] - e.f_lo[0]) + (e.f_hi[2] - e.f_hi[0]);
        const Vec3 e3 = e2 - e1;
        const Vec3 n = e1.cross(e2);
        const double l1 = e1.squaredNorm(), l2 = e2.squaredNorm(), l3 = e3.squaredNorm();
        const Vec3& longest = l1 >= l2 && l1 >= l3 ? e1 : (l2 >= l3 ? e2 : e3);
        d = {centre, n, n.cross(e1), n.cross(e2), n.cross(e3), longest.cross(centre.cross(longest)), Vec3::Zero()};
        return 6;
    }
};

/// Edge (a0, a1) against edge (b0, b1): F = (a0 + u (a1 - a0)) - (b0 + v (b1
/// - b0)) over the unit square, corners (0, 0), (1, 0), (0, 1), (1, 1).
struct EdgeEdge {
    static constexpr int CORNERS = 4;
    static std::array<Vec2, 4> root() { return {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(1, 1)}; }

    static Vec3 gap(const std::array<Vec3, 4>& x, const Vec2& w)
    {
        return (x[0] + w[0] * (x[1] - x[0])) - (x[2] + w[1] * (x[3] - x[2]));
    }
    static double squared_distance(const std::array<Vec3, 4>& x)
    {
        return edge_edge_distance(x[0], x[1], x[2], x[3]).squared_distance;
    }
    /// Beyond the axes: the image parallelogram's normal (a x b), its
    /// in-plane edge normals, and the gap at the centre as it is and
    /// without its components along each edge (for parallel edges, whose
    /// normal vanishes, that is the direction across both).
    static int directions(const Element<4>& e, const Vec3& centre, std::array<Vec3, 7>& d)
    {
        const Vec3 ea = (e.f_lo[1] - e.f_lo[0]) + (e.f_lo[3] - e.f_lo[2]) + (e.f_hi[1] - e.f_hi[0]) + (e.f_hi[3] - e.f_hi[2]);
        const Vec3 eb = (e.f_lo[2] - e.f_lo[0]) + (e.f_lo[3] - e.f_lo[1]) + (e.f_hi[2] - e.f_hi[0]) + (e.f_hi[3] - e.f_hi[1]);
        const Vec3 n = ea.cross(eb);
        d = {centre, n, n.cross(ea), n.cross(eb), ea.cross(centre.cross(ea)), eb.cross(centre.cross(eb)), Vec3::Zero()};
        return 6;
    }
};

template <class Pair>
class InclusionSearch {
public:
    static constexpr int K = Pair::CORNERS;
    using Node = Element<K>;

    InclusionSearch(const std::array<Vec3, 8>& points, const CcdOptions& options) : options_(options)
    {
        if (!(options.eta >= 0) || !std::isfinite(options.eta)) throw Error("ccd: eta must be a finite number >= 0");
        if (!(options.parameter_tolerance > 0)) throw Error("ccd: parameter_tolerance must be > 0");
        if (!(options.distance_tolerance >= 0)) throw Error("ccd: distance_tolerance must be >= 0");
        double magnitude = 0;
        for (const Vec3& p : points) {
            if (!p.allFinite()) throw Error("ccd: positions must be finite");
            magnitude = std::max(magnitude, p.cwiseAbs().maxCoeff());
        }
        for (int i = 0; i < 4; ++i) {
            motion_.start[i] = points[i];
            motion_.displacement[i] = points[i + 4] - points[i];
        }
        rounding_ = GAP_ROUNDING_FACTOR * magnitude + std::numeric_limits<double>::denorm_min();
        // A measured distance certifies a hit only within the minimum
        // separation itself: a pair resting just outside eta and moving apart
        // is no contact, and collision handling (which defends pairs that
        // start close at half their distance, below its distance tolerance)
        // would answer one with an impulse at t = 0. With eta = 0 a touching
        // pair's measured distance is rounding, not 0, so the distance
        // tolerance stands in for eta.
        const double reach = options.eta > 0 ? options.eta : options.distance_tolerance;
        reach_squared_ = reach * reach;
    }

    CcdResult run()
    {
        thread_local std::vector<Node> open;
        open.clear();
        Node root;
        root.t_lo = 0;
        root.t_hi = 1;
        root.w = Pair::root();
        fill(root.f_lo, 0.0, root.w, std::array<int, 4>{0, 1, 2, K - 1});
        fill(root.f_hi, 1.0, root.w, std::array<int, 4>{0, 1, 2, K - 1});
        // Time tolerance (Wang et al. 2021, section 5): the gap changes with t
        // at most `rate` per unit time in each coordinate (its t-derivative is
        // affine in w, so largest at a corner); over a slab no wider than
        // distance_tolerance / rate it moves by at most distance_tolerance.
        double rate = 0;
        for (int j = 0; j < K; ++j) rate = std::max(rate, (root.f_hi[j] - root.f_lo[j]).cwiseAbs().maxCoeff());
        // Without a distance tolerance the parameter tolerance bounds t too.
        thin_ = options_.distance_tolerance == 0 ? options_.parameter_tolerance
                : rate > options_.distance_tolerance ? std::max(MIN_TIME_TOLERANCE, options_.distance_tolerance / rate)
                                                     : 1.0;
        open.push_back(root);

        CcdResult result;
        double checked_lo = -1, checked_hi = -1;  // times whose distance was already measured
        auto hit = [&](const Node& e) {
            result.hit = true;
            result.toi = e.t_lo;
            for (const Node& o : open) result.toi = std::min(result.toi, o.t_lo);  // the same, by the order; kept for safety
            return result;
        };
        while (!open.empty()) {
            const Node e = open.back();
            open.pop_back();
            if (result.boxes++ >= options_.max_boxes) {
                result.budget_exhausted = true;
                return hit(e);
            }
            Vec3 lo, hi;
            if (excluded(e, lo, hi)) continue;
            // Everything before e.t_lo is excluded: if the primitives are
            // within eta (distance_tolerance if eta = 0) at t_lo, that is the
            // contact.
            if (e.t_lo != checked_lo) {
                checked_lo = e.t_lo;
                if (Pair::squared_distance(motion_.at(e.t_lo)) <= reach_squared_) return hit(e);
            }
            if ((hi - lo).maxCoeff() <= options_.distance_tolerance) return hit(e);  // positions known to tolerance
            if (e.t_hi - e.t_lo > thin_) {
                split_time(e, open);
                continue;
            }
            // A thin slab: the gap moves by at most distance_tolerance over
            // it, so a contact in it shows at t_hi within that tolerance.
            if (e.t_hi != checked_hi) {
                checked_hi = e.t_hi;
                if (Pair::squared_distance(motion_.at(e.t_hi)) <= reach_squared_) return hit(e);
            }
            if (!split_parameters(e, open)) return hit(e);  // narrower than parameter_tolerance
        }
        return result;
    }

private:
    /// f[j] = F(t, w[j]) for each j in `corners` (repeats allowed).
    template <std::size_t N>
    void fill(std::array<Vec3, K>& f, double t, const std::array<Vec2, K>& w, const std::array<int, N>& corners) const
    {
        const std::array<Vec3, 4> x = motion_.at(t);
        for (const int j : corners) f[j] = Pair::gap(x, w[j]);
    }

    /// True when no point of the element's hull, widened by rounding, comes
    /// within eta of 0. Also returns the hull's bounding box.
    bool excluded(const Node& e, Vec3& lo, Vec3& hi) const
    {
        lo = e.f_lo[0];
        hi = e.f_lo[0];
        for (int j = 0; j < K; ++j) {
            lo = lo.cwiseMin(e.f_lo[j]).cwiseMin(e.f_hi[j]);
            hi = hi.cwiseMax(e.f_lo[j]).cwiseMax(e.f_hi[j]);
        }
        // Axes: the gap's norm is at least the norm of each coordinate's
        // distance from 0 (0 where the widened interval holds 0); testing
        // each coordinate against eta alone would be the infinity norm. The
        // distances are shrunk by a few ulps so that their rounded squares
        // never overestimate.
        double below = 0;
        for (int k = 0; k < 3; ++k) {
            const double d = lo[k] - rounding_ > 0.0 ? lo[k] - rounding_ : (hi[k] + rounding_ < 0.0 ? -(hi[k] + rounding_) : 0.0);
            const double shrunk = d * (1.0 - 8.0 * std::numeric_limits<double>::epsilon());
            below += shrunk * shrunk;
        }
        if (below > options_.eta * options_.eta) return true;

        const double largest = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
        const double value_error = rounding_ + DOT_ROUNDING_FACTOR * largest;  // per unit of |d|_1
        Vec3 centre = Vec3::Zero();
        for (int j = 0; j < K; ++j) centre += e.f_lo[j] + e.f_hi[j];
        std::array<Vec3, 7> directions;
        const int count = Pair::directions(e, centre, directions);
        for (int i = 0; i < count; ++i)
            if (separates(e, directions[i], value_error)) return true;
        return false;
    }

    /// True when direction d (any nonzero vector; its rounding does not
    /// matter) separates the element's corner values from the eta-ball:
    /// d . F > eta |d| (or < -eta |d|) at every corner, with each computed
    /// dot product's error bounded by |d|_1 times value_error.
    bool separates(const Node& e, Vec3 d, double value_error) const
    {
        const double size = d.cwiseAbs().maxCoeff();
        if (!(size > 0) || !std::isfinite(size)) return false;
        const int exponent = std::ilogb(size);  // scale by a power of 2 (exact) to |d|_inf in [1, 2)
        for (int k = 0; k < 3; ++k) d[k] = std::ldexp(d[k], -exponent);
        double low = std::numeric_limits<double>::infinity(), high = -low;
        for (int j = 0; j < K; ++j) {
            const double a = d.dot(e.f_lo[j]), b = d.dot(e.f_hi[j]);
            low = std::min(low, std::min(a, b));
            high = std::max(high, std::max(a, b));
            if (low <= 0 && high >= 0) return false;
        }
        const double margin = (d.lpNorm<1>() * value_error + options_.eta * d.norm()) * MARGIN_WIDENING + UNDERFLOW_SLACK;
        return low > margin || high < -margin;
    }

    /// Halves e in time; pushes the later half first, so the earlier is
    /// examined first.
    void split_time(const Node& e, std::vector<Node>& open) const
    {
        const double mid = 0.5 * (e.t_lo + e.t_hi);  // exact: halving a dyadic interval
        Node later = e, earlier = e;
        fill(later.f_lo, mid, e.w, std::array<int, 4>{0, 1, 2, K - 1});
        later.t_lo = mid;
        earlier.t_hi = mid;
        earlier.f_hi = later.f_lo;
        open.push_back(later);
        open.push_back(earlier);
    }

    /// Halves e's parameter polygon across the side along which the gap
    /// changes most (not the widest: along a sliver triangle's short side the
    /// gap hardly changes). Sides narrower than parameter_tolerance in both
    /// parameters are not split; false when none is left.
    bool split_parameters(const Node& e, std::vector<Node>& open) const
    {
        auto change = [&](int i, int j) {
            const Vec2 side = e.w[j] - e.w[i];
            if (side.cwiseAbs().maxCoeff() <= options_.parameter_tolerance) return -1.0;
            return std::max((e.f_lo[j] - e.f_lo[i]).cwiseAbs().maxCoeff(), (e.f_hi[j] - e.f_hi[i]).cwiseAbs().maxCoeff());
        };
        Node first = e, second = e;
        if constexpr (K == 3) {
            // Bisect side (i, j) of the triangle at its midpoint m: (m, j, k)
            // and (i, m, k) keep the orientation and cover it exactly.
            static constexpr int SIDES[3][2] = {{0, 1}, {1, 2}, {2, 0}};
            int best = -1;
            double most = -1;
            for (int s = 0; s < 3; ++s) {
                const double c = change(SIDES[s][0], SIDES[s][1]);
                if (c > most) most = c, best = s;
            }
            if (most < 0) return false;
            const int i = SIDES[best][0], j = SIDES[best][1];
            const Vec2 m = 0.5 * (e.w[i] + e.w[j]);  // exact: dyadic
            first.w[i] = m;
            second.w[j] = m;
            fill(first.f_lo, e.t_lo, first.w, std::array<int, 1>{i});
            fill(first.f_hi, e.t_hi, first.w, std::array<int, 1>{i});
            second.f_lo[j] = first.f_lo[i];
            second.f_hi[j] = first.f_hi[i];
        } else {
            // Rectangle corners (u0 v0), (u1 v0), (u0 v1), (u1 v1): split u
            // through sides 0-1 and 2-3, or v through sides 0-2 and 1-3.
            const double along_u = std::max(change(0, 1), change(2, 3)), along_v = std::max(change(0, 2), change(1, 3));
            if (along_u < 0 && along_v < 0) return false;
            const bool u = along_u >= along_v;
            const int a0 = 0, a1 = u ? 1 : 2, b0 = u ? 2 : 1, b1 = 3;  // sides (a0, a1) and (b0, b1) are halved
            const Vec2 ma = 0.5 * (e.w[a0] + e.w[a1]), mb = 0.5 * (e.w[b0] + e.w[b1]);
            first.w[a1] = ma;
            first.w[b1] = mb;
            second.w[a0] = ma;
            second.w[b0] = mb;
            fill(first.f_lo, e.t_lo, first.w, std::array<int, 2>{a1, b1});
            fill(first.f_hi, e.t_hi, first.w, std::array<int, 2>{a1, b1});
            second.f_lo[a0] = first.f_lo[a1];
            second.f_lo[b0] = first.f_lo[b1];
            second.f_hi[a0] = first.f_hi[a1];
            second.f_hi[b0] = first.f_hi[b1];
        }
        open.push_back(second);
        open.push_back(first);
        return true;
    }

    CcdOptions options_;
    Motion motion_;
    double rounding_ = 0;        ///< bound on each computed gap coordinate's error, metres
    double reach_squared_ = 0;   ///< eta^2, or distance_tolerance^2 when eta = 0
    double thin_ = 1;            ///< time tolerance: slabs at most this wide are split in w only
};

} // namespace

CcdResult vertex_face_ccd(const Vec3& p_t0, const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& p_t1,
                          const Vec3& a_t1, const Vec3& b_t1, const Vec3& c_t1, const CcdOptions& options)
{
    return InclusionSearch<VertexFace>({p_t0, a_t0, b_t0, c_t0, p_t1, a_t1, b_t1, c_t1}, options).run();
}

CcdResult edge_edge_ccd(const Vec3& a0_t0, const Vec3& a1_t0, const Vec3& b0_t0, const Vec3& b1_t0, const Vec3& a0_t1,
                        const Vec3& a1_t1, const Vec3& b0_t1, const Vec3& b1_t1, const CcdOptions& options)
{
    return InclusionSearch<EdgeEdge>({a0_t0, a1_t0, b0_t0, b1_t0, a0_t1, a1_t1, b0_t1, b1_t1}, options).run();
}

} // namespace finesse
