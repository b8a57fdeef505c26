#pragma once
// Discrete Shells bending energy of one hinge (Grinspun, Hirani, Desbrun and
// Schröder 2003, "Discrete Shells", section 4): value, gradient and Hessian
// together.

#include "geometry/types.hpp"
#include "solver/element_energy.hpp"

#include <Eigen/Core>

namespace finesse {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

/// A hinge triangle is degenerate when its double area |n| is at most this
/// times its longest edge squared, i.e. when its height over the longest edge
/// is below 1e-10 (dimensionless, relative to the triangle's own size). Below
/// that, rounding (~1e-16 of the longest edge squared in n) turns the normal's
/// direction by more than ~1e-6 rad, so the angle is noise, and the angle's
/// derivatives (~1/height, ~1/height^2) only grow.
inline constexpr double HINGE_DEGENERATE_ASPECT = 1e-10;

/// A hinge: edge (x0, x1) shared by triangles (x0, x1, x2) and (x1, x0, x3) —
/// i.e. x2 and x3 are the opposite vertices, and the two triangles are
/// consistently wound.
/// Rest data come from the uv (rest) shape: the rest edge length (m) and the
/// sum of the two rest triangle areas (m^2), plus the rest dihedral angle in
/// (-pi, pi] with the sign convention of dihedral_angle (0 = flat; a design
/// crease otherwise).
struct HingeRest {
    double edge_length = 0;  ///< rest length of edge (x0, x1), m; >= 0
    double area_sum = 0;     ///< rest area of (x0, x1, x2) plus that of (x1, x0, x3), m^2; > 0
    double rest_angle = 0;   ///< rest dihedral angle, rad, in (-pi, pi]
    /// Factor on the hinge's stiffness, in (0, 1]: hinge_stiffness_scale()
    /// of its rest wings (1 unless a wing is a sliver).
    double stiffness_scale = 1;
};

/// A hinge's rest wing is thin when its height over the hinge edge is below
/// this fraction of the edge's length (dimensionless; a right isosceles grid
/// triangle has 0.5 over its hypotenuse, 1 over a leg).
///
/// Why: the angle's gradient at a wing's far vertex is the normal over the
/// wing's height (bending.cpp), so the Hessian 2 k grad theta grad theta^T
/// grows like k / height^2 while k (Discrete Shells' 3 |e|^2 / A, A the two
/// wings' area) stays that of the other wing. A sliver 1e-7 of its edge
/// high makes it ~1e14 times a regular hinge's, and M + h^2 K then loses its
/// positive definiteness to rounding (docs/benchmarks.md, "Stability under
/// stress", measured NotPositiveDefinite from slivers of 1e-7 on, at rest).
inline constexpr double HINGE_THIN_ASPECT = 1e-3;

/// The stiffness factor of a hinge with rest wing areas `area0`, `area1`
/// (m^2) on a rest edge of `edge_length` (m): with a = the thinner wing's
/// height over the edge / edge_length = 2 min(area0, area1) / edge_length^2,
/// 1 for a >= HINGE_THIN_ASPECT and (a / HINGE_THIN_ASPECT)^2 below, so that
/// the Hessian, ~ k / (a edge_length)^2, stays below ~ k / (HINGE_THIN_ASPECT
/// edge_length)^2, 1e6 times a regular hinge's, however thin the wing: a
/// sliver carries almost no area, and its bending is left to the hinges of
/// the regular triangles around it. Continuous in a; constant over a
/// simulation (rest data), so energy, gradient and Hessian stay consistent.
/// 1 for edge_length <= 0 (no edge to be thin against).
double hinge_stiffness_scale(double area0, double area1, double edge_length);

using ElementEnergy12 = ElementEnergy<12>;

/// Signed dihedral angle theta in (-pi, pi] between the normals
/// n1 = (x1 - x0) x (x2 - x0) of triangle (x0, x1, x2) and
/// n2 = (x3 - x0) x (x1 - x0) of triangle (x1, x0, x3); 0 when flat.
/// Sign: theta > 0 when the hinge folds toward n1, i.e. x3 lies on the side n1
/// points to (equivalently x2 on the side n2 points to): the sheet bends
/// toward the side its normals face, a valley seen from there. Mirroring the
/// hinge negates theta; relabelling it (x1, x0, x3, x2) keeps theta.
/// Folded flat (x3 on x2's side, in its plane) is +pi, never -pi.
/// Computed as atan2((n2 x n1) . e, |e| n1 . n2) with e = x1 - x0, which is
/// atan2 of |n1| |n2| |e| (sin theta, cos theta): accurate near 0 and near pi,
/// unlike acos.
/// Degenerate hinge (a triangle with |n| <= HINGE_DEGENERATE_ASPECT * longest
/// edge^2, including a zero-length edge): returns 0.
double dihedral_angle(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3);

/// Discrete Shells bending energy of one hinge (Grinspun et al. 2003, section 4,
/// with h_e = a third of the mean of the two rest heights, so
/// |e|/h_e = 3 |e|^2 / area_sum), scaled down for sliver wings
/// (HingeRest::stiffness_scale, hinge_stiffness_scale):
///   E = stiffness_scale * bending * 3 * edge_length^2 / area_sum * (theta - rest_angle)^2,
/// theta = dihedral_angle(x0, x1, x2, x3); `bending` in N m, E in J.
/// Gradient and Hessian are exact (closed form, see bending.cpp). E is smooth
/// in the positions except where theta wraps at +-pi, which needs the two
/// triangles to pass through each other (collision handling prevents it).
/// projection (element_energy.hpp; value and gradient are unchanged): NONE
/// gives the exact Hessian 2 k (grad theta grad theta^T + (theta - rest_angle)
/// hess theta); EIGEN its nearest PSD matrix (a 12x12 eigen-decomposition);
/// REDUCED and PER_TERM the Gauss-Newton Hessian 2 k grad theta grad theta^T: E is the
/// square of the residual sqrt(k) (theta - rest_angle), and Gauss-Newton
/// (Nocedal and Wright, Numerical Optimization, 2nd ed., section 10.3) drops
/// the residual times its Hessian, here (theta - rest_angle) hess theta. That
/// makes it PSD (rank one) and exact at the rest angle, and skips hess theta,
/// most of the element's cost. The gradient, hence the equilibrium and a converged
/// Newton solve, is unchanged; docs/benchmarks.md measures what the linearised
/// step loses.
/// Degenerate hinge (see dihedral_angle): the angle is undefined, so the whole
/// element is zero (value, gradient and Hessian); never NaN.
/// Throws finesse::Error if rest.area_sum is not a positive number or
/// rest.stiffness_scale is not in (0, 1].
ElementEnergy12 bending_energy(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, const HingeRest& rest,
                               double bending, HessianProjection projection);

/// bending_energy(...).value alone (the same bits), without derivatives:
/// for line searches and energy reports.
double bending_energy_value(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, const HingeRest& rest,
                            double bending);

} // namespace finesse
