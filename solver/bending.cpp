#include "solver/bending.hpp"

#include "geometry/error.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace finesse {
namespace {

using Mat3 = Eigen::Matrix3d;

/// [a]x, the matrix with [a]x b = a x b.
Mat3 cross_matrix(const Vec3& a)
{
    Mat3 m;
    m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
    return m;
}

/// Triangle (a, b, c) with double-area normal n is degenerate (see
/// HINGE_DEGENERATE_ASPECT). Written as !(>) so NaN input counts as degenerate.
bool degenerate_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n)
{
    const double longest_sq = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    return !(n.norm() > HINGE_DEGENERATE_ASPECT * longest_sq);
}

/// The edge and the two unnormalised normals of a hinge (|n| = twice the area).
struct HingeFrame {
    Vec3 e;   ///< x1 - x0
    Vec3 n1;  ///< (x1 - x0) x (x2 - x0), normal of (x0, x1, x2)
    Vec3 n2;  ///< (x3 - x0) x (x1 - x0), normal of (x1, x0, x3)
    bool degenerate = false;
};

HingeFrame hinge_frame(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3)
{
    HingeFrame f;
    f.e = x1 - x0;
    f.n1 = f.e.cross(x2 - x0);
    f.n2 = (x3 - x0).cross(f.e);
    f.degenerate = degenerate_triangle(x0, x1, x2, f.n1) || degenerate_triangle(x1, x0, x3, f.n2);
    return f;
}

/// theta from a non-degenerate frame: n2 x n1 = |n1| |n2| sin(theta) e^, so both
/// atan2 arguments carry the factor |e| |n1| |n2|. The sine comes from n2 x n1
/// rather than the equal |e|^2 n1 . (x3 - x0): rounding tilts n1 off the edge by
/// ~1e-16 of the longest edge, which the long along-edge part of x3 - x0 turns
/// into a sine error of up to ~1e-16 L^2 / (h1 h2) relative (1e-8 rad seen for
/// two wings of aspect 1e-5; the finite-difference tests caught it, see the
/// regression case), whereas the cross product stays at ~1e-16 L / h.
double angle(const HingeFrame& f)
{
    const double theta = std::atan2(f.n2.cross(f.n1).dot(f.e), f.e.norm() * f.n1.dot(f.n2));
    // atan2(-0.0, negative) is -pi; the range is (-pi, pi].
    return theta == -std::numbers::pi ? std::numbers::pi : theta;
}

} // namespace

double dihedral_angle(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3)
{
    const HingeFrame f = hinge_frame(x0, x1, x2, x3);
    return f.degenerate ? 0.0 : angle(f);
}

namespace {

void check_rest(const HingeRest& rest)
{
    if (!(rest.area_sum > 0) || !std::isfinite(rest.area_sum))
        throw Error("bending_energy: rest area_sum must be a positive number");
    if (!(rest.stiffness_scale > 0 && rest.stiffness_scale <= 1))
        throw Error("bending_energy: rest stiffness_scale must be in (0, 1]");
}

/// k = scale * bending * 3 |e0|^2 / A of E = k (theta - theta0)^2 (Discrete
/// Shells, section 4; the scale: hinge_stiffness_scale).
double stiffness(const HingeRest& rest, double bending)
{
    return rest.stiffness_scale * bending * 3.0 * rest.edge_length * rest.edge_length / rest.area_sum;
}

} // namespace

double hinge_stiffness_scale(double area0, double area1, double edge_length)
{
    if (!(edge_length > 0)) return 1.0;
    const double aspect = 2.0 * std::min(area0, area1) / (edge_length * edge_length);
    if (aspect >= HINGE_THIN_ASPECT) return 1.0;
    const double ratio = std::max(aspect, 0.0) / HINGE_THIN_ASPECT;
    // A zero-area wing has no rest data (triangle_rest throws); the floor
    // only keeps the factor in (0, 1] for any input.
    return std::max(ratio * ratio, std::numeric_limits<double>::min());
}

double bending_energy_value(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, const HingeRest& rest,
                            double bending)
{
    check_rest(rest);
    const HingeFrame f = hinge_frame(x0, x1, x2, x3);
    if (f.degenerate) return 0.0;
    const double delta = angle(f) - rest.rest_angle;
    return stiffness(rest, bending) * delta * delta;
}

ElementEnergy12 bending_energy(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3, const HingeRest& rest,
                               double bending, HessianProjection projection)
{
    check_rest(rest);
    ElementEnergy12 out;
    const HingeFrame f = hinge_frame(x0, x1, x2, x3);
    if (f.degenerate) return out;  // theta undefined: the hinge contributes nothing (header)

    const std::array<Vec3, 4> x{x0, x1, x2, x3};
    const double theta = angle(f);

    // ---- gradient of theta -------------------------------------------------
    // Bridson, Marino and Fedkiw 2003, the bending model's "modes" u1..u4;
    // Tamstorf and Grinspun 2013, the hinge-angle gradient. With
    // m_w = n_w / |n_w|^2 (unit normal over twice the area) and e^ = e / |e|:
    //   dtheta/dx2 = |e| m1,   dtheta/dx3 = |e| m2,
    //   dtheta/dx0 = ((x2 - x1) . e^) m1 + ((x3 - x1) . e^) m2,
    //   dtheta/dx1 = ((x0 - x2) . e^) m1 + ((x0 - x3) . e^) m2.
    // |e| m1 is the unit normal over the height of x2 over the edge: moving x2
    // along n1 turns wing 1 about the edge. The x0 and x1 rows follow from
    // translation and rotation invariance (the four rows sum to zero).
    // So dtheta/dx_i = sum over wings w of c_wi m_w, with scalar coefficients c_wi.
    const double len = f.e.norm();
    const Vec3 e_hat = f.e / len;
    // coefficient c_wi: wing w (0: triangle (x0, x1, x2), 1: (x1, x0, x3)),
    // vertex i; each is |e|, 0, or a projection (x_p - x_q) . e^ with
    // (p, q) = along[w][i].
    constexpr std::array<std::array<std::array<int, 2>, 4>, 2> along{{
        {{{2, 1}, {0, 2}, {-1, 0}, {-1, -1}}},
        {{{3, 1}, {0, 3}, {-1, -1}, {-1, 0}}},
    }};  // {-1, 0}: |e|; {-1, -1}: 0
    std::array<std::array<double, 4>, 2> c_value{};
    for (int w = 0; w < 2; ++w)
        for (int i = 0; i < 4; ++i) {
            const auto [p, q] = along[w][i];
            c_value[w][i] = p >= 0 ? (x[p] - x[q]).dot(e_hat) : (q == 0 ? len : 0.0);
        }
    const std::array<Vec3, 2> n{f.n1, f.n2};
    std::array<Vec3, 2> m;
    for (int w = 0; w < 2; ++w) m[w] = n[w] / n[w].squaredNorm();

    Vec12 grad_theta;
    for (int i = 0; i < 4; ++i) grad_theta.segment<3>(3 * i) = c_value[0][i] * m[0] + c_value[1][i] * m[1];

    // ---- the energy (Discrete Shells, section 4) -----------------------------
    // E = k (theta - theta0)^2 with k = bending * 3 |e0|^2 / A, so
    // grad E = 2 k (theta - theta0) grad theta,
    // hess E = 2 k (grad theta grad theta^T + (theta - theta0) hess theta).
    const double k = stiffness(rest, bending);
    const double delta = theta - rest.rest_angle;
    out.value = k * delta * delta;
    out.gradient = 2.0 * k * delta * grad_theta;
    if (projection == HessianProjection::REDUCED || projection == HessianProjection::PER_TERM) {
        // Gauss-Newton (header): the first term only, PSD by construction.
        // The outer product is evaluated before it is scaled, so that it
        // stays exactly symmetric (Eigen would fold 2k into one factor).
        const Mat12 outer = grad_theta * grad_theta.transpose();
        out.hessian = (2.0 * k) * outer;
        return out;
    }

    // ---- Hessian of theta (closed form, product rule on the gradient) -------
    //   d2theta/dx_i dx_j = sum_w m_w (dc_wi/dx_j)^T + c_wi (dm_w/dn_w) (dn_w/dx_j),
    //   dm/dn = (I - 2 n n^T / |n|^2) / |n|^2,
    //   n1 = (x1 - x0) x (x2 - x0): dn1/dx0 = [x2 - x1]x, dn1/dx1 = -[x2 - x0]x, dn1/dx2 = [x1 - x0]x,
    //   n2 = (x3 - x0) x (x1 - x0): dn2/dx0 = [x1 - x3]x, dn2/dx1 = [x3 - x0]x, dn2/dx3 = -[x1 - x0]x.
    // Derived here by the product rule rather than copied from Tamstorf and
    // Grinspun 2013 (who give the same Hessian grouped differently); no
    // automatic differentiation. tests/solver/bending.cpp checks it against
    // central differences of the gradient.
    const Mat3 identity = Mat3::Identity();
    // d e^ / d x1 = (I - e^ e^T) / |e| = -d e^ / d x0.
    const Mat3 d_e_hat = (identity - e_hat * e_hat.transpose()) / len;
    // The coefficients' gradients: d|e| = (-e^, e^, 0, 0) on (x0, x1);
    // d((x_p - x_q) . e^) = e^ on x_p, -e^ on x_q, and +-(d e^ / d x1) (x_p - x_q) on x1, x0.
    std::array<std::array<Vec12, 4>, 2> c_gradient;
    for (int w = 0; w < 2; ++w)
        for (int i = 0; i < 4; ++i) {
            Vec12& g = c_gradient[w][i];
            g.setZero();
            const auto [p, q] = along[w][i];
            if (p < 0) {
                if (q == 0) {
                    g.segment<3>(3) = e_hat;
                    g.segment<3>(0) = -e_hat;
                }
                continue;
            }
            const Vec3 d = x[p] - x[q];
            g.segment<3>(3 * p) += e_hat;
            g.segment<3>(3 * q) -= e_hat;
            g.segment<3>(3) += d_e_hat * d;
            g.segment<3>(0) -= d_e_hat * d;
        }
    const Mat3 zero3 = Mat3::Zero();
    const std::array<std::array<Mat3, 4>, 2> dn{{
        {cross_matrix(x2 - x1), -cross_matrix(x2 - x0), cross_matrix(x1 - x0), zero3},
        {cross_matrix(x1 - x3), cross_matrix(x3 - x0), zero3, -cross_matrix(x1 - x0)},
    }};
    std::array<Mat3, 2> dm_dn;
    for (int w = 0; w < 2; ++w) {
        const double sq = n[w].squaredNorm();
        dm_dn[w] = (identity - 2.0 * n[w] * n[w].transpose() / sq) / sq;
    }
    Mat12 hess_theta;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            Mat3 block = Mat3::Zero();
            for (int w = 0; w < 2; ++w)
                block += m[w] * c_gradient[w][i].segment<3>(3 * j).transpose() + c_value[w][i] * dm_dn[w] * dn[w][j];
            hess_theta.block<3, 3>(3 * i, 3 * j) = block;
        }
    // Symmetric in exact arithmetic; remove the rounding asymmetry.
    hess_theta = (0.5 * (hess_theta + hess_theta.transpose())).eval();

    out.hessian = 2.0 * k * (grad_theta * grad_theta.transpose() + delta * hess_theta);
    if (projection == HessianProjection::EIGEN) project_to_psd(out.hessian);
    return out;
}

} // namespace finesse
