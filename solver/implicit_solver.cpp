#include "solver/implicit_solver.hpp"

#include "geometry/error.hpp"
#include "solver/constraint_filter.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <cstdio>
#include <optional>

namespace finesse {

const char* to_string(Integrator integrator)
{
    return integrator == Integrator::BDF2 ? "bdf2" : "backward-euler";
}

Integrator parse_integrator(const std::string& name)
{
    if (name == "backward-euler") return Integrator::BACKWARD_EULER;
    if (name == "bdf2") return Integrator::BDF2;
    throw Error("unknown integrator '" + name + "' (known: backward-euler, bdf2)");
}

/// The step being taken, as an incremental potential (see the header):
///   Phi(x) = 1/2 |x - x_hat|_M^2 + h^2 E(x) + h alpha 1/2 |x - x_ref|_K0^2
/// Backward Euler: h = dt, x_ref = x_n, x_hat = x_n + h v_n + h^2 g, and
/// v_{n+1} = (x_{n+1} - x_n) / h. BDF2 (Choi and Ko 2002, rewritten):
/// h = 2 dt / 3, x_ref = (4 x_n - x_{n-1}) / 3, x_hat = x_ref + h (4 v_n -
/// v_{n-1}) / 3 + h^2 g, v_{n+1} = (x_{n+1} - x_ref) / h. The damping term gives
/// the force -alpha K0 v, the stiffness-proportional part of Rayleigh
/// damping (Rayleigh, The Theory of Sound, 1877, vol. 1 section 97), with K0
/// the (projected) elastic Hessian at x_n.
struct ImplicitSolver::Target {
    double h = 0;
    double dt = 0;
    std::vector<Vec3> x_hat, x_ref;
};

namespace {
constexpr double ARMIJO_FRACTION = 1e-4;  // sufficient decrease, Nocedal and Wright 3.1
constexpr int MAX_LINE_SEARCH_HALVINGS = 30;

std::string number(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", value);
    return text;
}

template <std::size_t N>
std::string corners(const std::array<int32_t, N>& v)
{
    std::string out = "vertices";
    for (std::size_t k = 0; k < N; ++k) out += (k == 0 ? " " : ", ") + std::to_string(v[k]);
    return out;
}

bool all_finite(const double* values, std::size_t count)
{
    return std::all_of(values, values + count, [](double d) { return std::isfinite(d); });
}

constexpr const char* AXIS[3] = {"x", "y", "z"};
} // namespace

ImplicitSolver::ImplicitSolver(const Mesh& mesh, std::vector<int32_t> pinned, const Material& material,
                               const IntegratorOptions& options)
    : mesh_(mesh), topo_(Topology::build(mesh)), material_(material), options_(options),
      rest_(build_rest_state(mesh, topo_, material)), linear_(options.linear_solve),
      filtered_solver_(options.linear_solve.split_rows),
      target_(std::make_unique<Target>())
{
    check_material(material, "material");
    if (options.newton_iterations < 1) throw Error("integrator: newton_iterations must be >= 1");
    pinned_mask_.assign(mesh.x.size(), 0);
    for (int32_t v : pinned) {
        if (v < 0 || v >= mesh.vertex_count()) throw Error("pinned vertex " + std::to_string(v) + " out of range");
        pinned_mask_[v] = 1;
    }
    dof_of_vertex_.assign(mesh.x.size(), -1);
    for (int32_t v = 0; v < mesh.vertex_count(); ++v)
        if (!pinned_mask_[v]) dof_of_vertex_[v] = free_vertices_++;
    triangle_gradients_.resize(9 * mesh.triangles.size());
    triangle_hessians_.resize(81 * mesh.triangles.size());
    hinge_gradients_.resize(12 * rest_.hinges.size());
    hinge_hessians_.resize(144 * rest_.hinges.size());
    build_pattern();
    build_gather();
}

ImplicitSolver::~ImplicitSolver() = default;
ImplicitSolver::ImplicitSolver(ImplicitSolver&&) noexcept = default;

void ImplicitSolver::build_pattern()
{
    // The block pattern: per free vertex j, the sorted free vertices i that
    // share an element with it (j itself for the mass).
    std::vector<std::vector<int32_t>> neighbours(free_vertices_);
    auto link = [&](const auto& corners) {
        for (int32_t a : corners)
            for (int32_t b : corners) {
                const int32_t i = dof_of_vertex_[a], j = dof_of_vertex_[b];
                if (i >= 0 && j >= 0) neighbours[j].push_back(i);
            }
    };
    for (int32_t j = 0; j < free_vertices_; ++j) neighbours[j].push_back(j);
    for (const Tri& t : mesh_.triangles) link(t);
    for (const Hinge& h : rest_.hinges) link(h.v);
    block_column_start_.assign(free_vertices_ + 1, 0);
    for (int32_t j = 0; j < free_vertices_; ++j) {
        std::sort(neighbours[j].begin(), neighbours[j].end());
        neighbours[j].erase(std::unique(neighbours[j].begin(), neighbours[j].end()), neighbours[j].end());
        block_column_start_[j + 1] = block_column_start_[j] + static_cast<int32_t>(neighbours[j].size());
    }
    // Scalar CSC: column 3j + d holds the 3 rows of each block of column j.
    const int32_t n = 3 * free_vertices_;
    matrix_.resize(n, n);
    const int64_t nnz = 9 * static_cast<int64_t>(block_column_start_.back());
    matrix_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
    int32_t k = 0;
    for (int32_t j = 0; j < free_vertices_; ++j)
        for (int d = 0; d < 3; ++d) {
            matrix_.outerIndexPtr()[3 * j + d] = k;
            for (int32_t i : neighbours[j])
                for (int r = 0; r < 3; ++r) matrix_.innerIndexPtr()[k++] = 3 * i + r;
        }
    matrix_.outerIndexPtr()[n] = k;
    std::fill(matrix_.valuePtr(), matrix_.valuePtr() + nnz, 0.0);
    damping_stiffness_ = matrix_;
    stiffness_.setZero(static_cast<Eigen::Index>(nnz));

    diagonal_slots_.resize(free_vertices_);
    for (int32_t j = 0; j < free_vertices_; ++j) {
        const auto p = std::lower_bound(neighbours[j].begin(), neighbours[j].end(), j) - neighbours[j].begin();
        for (int r = 0; r < 3; ++r)
            diagonal_slots_[j][r] = matrix_.outerIndexPtr()[3 * j + r] + 3 * static_cast<int32_t>(p) + r;
    }
}

void ImplicitSolver::build_gather()
{
    // Block index of (free i, free j): block_column_start_[j] + position of i
    // in column j's rows (the rows of the block column's first scalar column).
    auto block_of = [&](int32_t i, int32_t j) {
        const int* begin = matrix_.innerIndexPtr() + matrix_.outerIndexPtr()[3 * j];
        const int* end = matrix_.innerIndexPtr() + matrix_.outerIndexPtr()[3 * j + 1];
        return block_column_start_[j] + static_cast<int32_t>((std::lower_bound(begin, end, 3 * i) - begin) / 3);
    };
    const int32_t blocks = block_column_start_.back();
    // Counting sort by block (or vertex), stable, so each list keeps element order.
    auto fill = [&](auto&& for_each, int32_t lists, std::vector<int32_t>& start, std::vector<int32_t>& items) {
        start.assign(lists + 1, 0);
        for_each([&](int32_t list, int32_t) { ++start[list + 1]; });
        for (int32_t b = 0; b < lists; ++b) start[b + 1] += start[b];
        items.resize(start.back());
        std::vector<int32_t> next(start.begin(), start.end() - 1);
        for_each([&](int32_t list, int32_t item) { items[next[list]++] = item; });
    };
    // Element e with n corners: Hessian block (a, b) starts at offset
    // size^2 e + 3 size b + 3 a (column-major, size = 3n), gradient a at size e + 3 a.
    auto element_blocks = [&](const auto& elements, const auto& corners_of, int n) {
        return [&, n](auto&& emit) {
            const int size = 3 * n;
            for (std::size_t e = 0; e < elements.size(); ++e) {
                const auto& c = corners_of(elements[e]);
                for (int b = 0; b < n; ++b)
                    for (int a = 0; a < n; ++a) {
                        const int32_t i = dof_of_vertex_[c[a]], j = dof_of_vertex_[c[b]];
                        if (i >= 0 && j >= 0)
                            emit(block_of(i, j), static_cast<int32_t>(size * size * e + 3 * size * b + 3 * a));
                    }
            }
        };
    };
    auto element_corners = [&](const auto& elements, const auto& corners_of, int n) {
        return [&, n](auto&& emit) {
            for (std::size_t e = 0; e < elements.size(); ++e) {
                const auto& c = corners_of(elements[e]);
                for (int a = 0; a < n; ++a)
                    if (const int32_t i = dof_of_vertex_[c[a]]; i >= 0)
                        emit(i, static_cast<int32_t>(3 * n * e + 3 * a));
            }
        };
    };
    const auto triangle_corners = [](const Tri& t) -> const Tri& { return t; };
    const auto hinge_corners = [](const Hinge& h) -> const auto& { return h.v; };
    if (81 * mesh_.triangles.size() + 144 * rest_.hinges.size() > static_cast<std::size_t>(INT32_MAX))
        throw Error("implicit solver: mesh too large for 32-bit element offsets");
    fill(element_blocks(mesh_.triangles, triangle_corners, 3), blocks, triangle_block_start_, triangle_block_);
    fill(element_blocks(rest_.hinges, hinge_corners, 4), blocks, hinge_block_start_, hinge_block_);
    fill(element_corners(mesh_.triangles, triangle_corners, 3), free_vertices_, triangle_corner_start_, triangle_corner_);
    fill(element_corners(rest_.hinges, hinge_corners, 4), free_vertices_, hinge_corner_start_, hinge_corner_);
}

void ImplicitSolver::set_bending_boost(std::span<const int32_t> hinges, double factor)
{
    if (!(factor >= 1) || !std::isfinite(factor))
        throw Error("set_bending_boost: factor " + std::to_string(factor) + " is not a finite number >= 1");
    const auto count = static_cast<int32_t>(rest_.hinges.size());
    for (const int32_t h : hinges)
        if (h < 0 || h >= count)
            throw Error("set_bending_boost: hinge " + std::to_string(h) + " out of range (" + std::to_string(count) +
                        " hinges)");
    boosted_hinges_ = 0;
    if (hinges.empty() || factor == 1) {
        bending_boost_.clear();
        return;
    }
    bending_boost_.assign(rest_.hinges.size(), 1.0);
    for (const int32_t h : hinges) bending_boost_[h] = factor;
    boosted_hinges_ = std::count(bending_boost_.begin(), bending_boost_.end(), factor);
}

RestRefresh ImplicitSolver::refresh_rest(const Mesh& mesh, std::span<const int32_t> touched)
{
    return refresh_rest_state(rest_, mesh, topo_, material_, touched);
}

void ImplicitSolver::evaluate_elements(const std::vector<Vec3>& x, bool hessian)
{
    // Without a Hessian, an element still computes one (the value and
    // gradient come with it); the cheapest is asked for.
    const HessianProjection projection = hessian ? options_.projection : HessianProjection::PER_TERM;
    const auto& tris = mesh_.triangles;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size()), [&](const auto& range) {
        for (std::size_t t = range.begin(); t != range.end(); ++t) {
            const ElementEnergy9 e = membrane_energy(x[tris[t][0]], x[tris[t][1]], x[tris[t][2]], rest_.triangles[t],
                                                     material_, projection);
            Eigen::Map<Vec9>(triangle_gradients_.data() + 9 * t) = e.gradient;
            if (hessian) Eigen::Map<Mat9>(triangle_hessians_.data() + 81 * t) = e.hessian;
        }
    });
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rest_.hinges.size()), [&](const auto& range) {
        for (std::size_t h = range.begin(); h != range.end(); ++h) {
            const auto& v = rest_.hinges[h].v;
            const ElementEnergy12 e = bending_energy(x[v[0]], x[v[1]], x[v[2]], x[v[3]], rest_.hinge_rest[h],
                                                     hinge_bending(h), projection);
            Eigen::Map<Vec12>(hinge_gradients_.data() + 12 * h) = e.gradient;
            if (hessian) Eigen::Map<Mat12>(hinge_hessians_.data() + 144 * h) = e.hessian;
        }
    });
}

void ImplicitSolver::gather(bool hessian)
{
    // Each gradient entry and matrix entry is written by one task, as 0 plus
    // its triangles' contributions in triangle order, then its hinges' in
    // hinge order: the bits of a serial scatter in element order, for any
    // number of threads.
    // Non-finite sums are flagged as they are written (nearly free: the
    // values are in registers); check_elements() then names the culprit.
    std::atomic<bool> non_finite = false;
    gradient_.resize(3 * free_vertices_);
    tbb::parallel_for(tbb::blocked_range<int32_t>(0, free_vertices_, 64), [&](const auto& range) {
        for (int32_t i = range.begin(); i != range.end(); ++i) {
            Vec3 sum = Vec3::Zero();
            for (int32_t c = triangle_corner_start_[i]; c < triangle_corner_start_[i + 1]; ++c)
                sum += Eigen::Map<const Vec3>(triangle_gradients_.data() + triangle_corner_[c]);
            for (int32_t c = hinge_corner_start_[i]; c < hinge_corner_start_[i + 1]; ++c)
                sum += Eigen::Map<const Vec3>(hinge_gradients_.data() + hinge_corner_[c]);
            gradient_.segment<3>(3 * i) = sum;
            if (!sum.allFinite()) non_finite.store(true, std::memory_order_relaxed);
        }
    });
    if (hessian) gather_hessian(non_finite);
    if (non_finite.load()) check_elements(hessian);
}

void ImplicitSolver::gather_hessian(std::atomic<bool>& non_finite)
{
    const int* outer = matrix_.outerIndexPtr();
    double* values = stiffness_.data();
    tbb::parallel_for(tbb::blocked_range<int32_t>(0, free_vertices_, 16), [&](const auto& range) {
        for (int32_t j = range.begin(); j != range.end(); ++j)
            for (int32_t b = block_column_start_[j]; b < block_column_start_[j + 1]; ++b) {
                Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
                for (int32_t c = triangle_block_start_[b]; c < triangle_block_start_[b + 1]; ++c)
                    sum += Eigen::Map<const Eigen::Matrix3d, 0, Eigen::OuterStride<9>>(triangle_hessians_.data() +
                                                                                       triangle_block_[c]);
                for (int32_t c = hinge_block_start_[b]; c < hinge_block_start_[b + 1]; ++c)
                    sum += Eigen::Map<const Eigen::Matrix3d, 0, Eigen::OuterStride<12>>(hinge_hessians_.data() +
                                                                                        hinge_block_[c]);
                const int32_t p = b - block_column_start_[j];
                for (int d = 0; d < 3; ++d)
                    for (int r = 0; r < 3; ++r) values[outer[3 * j + d] + 3 * p + r] = sum(r, d);
                if (!sum.allFinite()) non_finite.store(true, std::memory_order_relaxed);
            }
    });
}

void ImplicitSolver::check_elements(bool hessian) const
{
    // The first element (triangles, then hinges, in order) with a
    // non-finite gradient or Hessian entry.
    for (int32_t t = 0; t < mesh_.triangle_count(); ++t) {
        const bool gradient_ok = all_finite(triangle_gradients_.data() + 9 * static_cast<std::size_t>(t), 9);
        if (!gradient_ok || (hessian && !all_finite(triangle_hessians_.data() + 81 * static_cast<std::size_t>(t), 81)))
            throw Error("triangle " + std::to_string(t) + " (" + corners(mesh_.triangles[t]) + "): membrane " +
                        (gradient_ok ? "Hessian" : "gradient") + " is not finite");
    }
    for (std::size_t h = 0; h < rest_.hinges.size(); ++h) {
        const bool gradient_ok = all_finite(hinge_gradients_.data() + 12 * h, 12);
        if (!gradient_ok || (hessian && !all_finite(hinge_hessians_.data() + 144 * h, 144)))
            throw Error("hinge " + std::to_string(h) + " (" + corners(rest_.hinges[h].v) + "): bending " +
                        (gradient_ok ? "Hessian" : "gradient") + " is not finite");
    }
    // Every element finite: a sum overflowed. Name the first free vertex
    // whose force, or a stiffness entry in whose columns, is not finite.
    const int* outer = matrix_.outerIndexPtr();
    for (int32_t i = 0; i < free_vertices_; ++i) {
        const bool force = gradient_.segment<3>(3 * i).allFinite();
        const auto entries = static_cast<std::size_t>(outer[3 * i + 3] - outer[3 * i]);
        const bool stiffness = !hessian || all_finite(stiffness_.data() + outer[3 * i], entries);
        if (!force || !stiffness)
            throw Error("vertex " + std::to_string(vertex_of_free(i)) + ": the sum of its elements' finite " +
                        (force ? "stiffnesses" : "forces") + " is not finite");
    }
    throw Error("an element's gradient or Hessian is not finite, and none is found on a second look");
}

int32_t ImplicitSolver::vertex_of_free(int32_t i) const
{
    return static_cast<int32_t>(std::find(dof_of_vertex_.begin(), dof_of_vertex_.end(), i) - dof_of_vertex_.begin());
}

std::string ImplicitSolver::describe_column(int64_t column) const
{
    if (column < 0 || column >= 3 * static_cast<int64_t>(free_vertices_)) return "an unknown vertex";
    const int32_t i = static_cast<int32_t>(column / 3), d = static_cast<int32_t>(column % 3);
    const int32_t v = vertex_of_free(i);
    // The element with the largest stiffness at the vertex (the largest
    // diagonal entry of its Hessian's block there, any axis: the pivot that
    // fails is often an axis coupled to a stiff one): where the
    // conditioning is lost.
    std::string stiffest;
    double largest = -1;
    const auto consider = [&](const double* block, int stride, const std::string& name) {
        for (int r = 0; r < 3; ++r)
            if (block[stride * r + r] > largest) {
                largest = block[stride * r + r];
                stiffest = name;
            }
    };
    for (int32_t c = triangle_corner_start_[i]; c < triangle_corner_start_[i + 1]; ++c) {
        const int32_t t = triangle_corner_[c] / 9, a = (triangle_corner_[c] % 9) / 3;
        consider(triangle_hessians_.data() + 81 * static_cast<std::size_t>(t) + 9 * 3 * a + 3 * a, 9,
                 "triangle " + std::to_string(t) + " (" + corners(mesh_.triangles[t]) + ")");
    }
    for (int32_t c = hinge_corner_start_[i]; c < hinge_corner_start_[i + 1]; ++c) {
        const int32_t h = hinge_corner_[c] / 12, a = (hinge_corner_[c] % 12) / 3;
        consider(hinge_hessians_.data() + 144 * static_cast<std::size_t>(h) + 12 * 3 * a + 3 * a, 12,
                 "hinge " + std::to_string(h) + " (" + corners(rest_.hinges[h].v) + ")");
    }
    std::string out = "vertex " + std::to_string(v) + " (" + AXIS[d] + ", mass " + number(rest_.vertex_mass[v]) + " kg";
    if (largest >= 0) out += "; its stiffest element: " + stiffest + ", " + number(largest) + " N/m";
    // Rounding in the elimination can surface a vertex or more away from
    // its cause: the cloth's stiffest element too.
    const std::string at_vertex = stiffest;
    largest = -1;
    for (int32_t t = 0; t < mesh_.triangle_count(); ++t)
        for (int a = 0; a < 3; ++a)
            if (dof_of_vertex_[mesh_.triangles[t][a]] >= 0)
                consider(triangle_hessians_.data() + 81 * static_cast<std::size_t>(t) + 9 * 3 * a + 3 * a, 9,
                         "triangle " + std::to_string(t) + " (" + corners(mesh_.triangles[t]) + ")");
    for (std::size_t h = 0; h < rest_.hinges.size(); ++h)
        for (int a = 0; a < 4; ++a)
            if (dof_of_vertex_[rest_.hinges[h].v[a]] >= 0)
                consider(hinge_hessians_.data() + 144 * h + 12 * 3 * a + 3 * a, 12,
                         "hinge " + std::to_string(h) + " (" + corners(rest_.hinges[h].v) + ")");
    if (largest >= 0 && stiffest != at_vertex) out += "; the cloth's: " + stiffest + ", " + number(largest) + " N/m";
    return out + ")";
}

void ImplicitSolver::evaluate(const std::vector<Vec3>& x, bool hessian)
{
    evaluate_elements(x, hessian);
    gather(hessian);
}

void ImplicitSolver::write_system(double h2, double h_alpha)
{
    double* a = matrix_.valuePtr();
    const double* k = stiffness_.data();
    const double* k0 = damping_stiffness_.valuePtr();
    const bool damped = material_.damping > 0;
    const auto nnz = static_cast<std::size_t>(matrix_.nonZeros());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nnz, 4096), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) a[i] = damped ? h2 * k[i] + h_alpha * k0[i] : h2 * k[i];
    });
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v) {
        const int32_t i = dof_of_vertex_[v];
        if (i < 0) continue;
        for (int r = 0; r < 3; ++r) a[diagonal_slots_[i][r]] += rest_.vertex_mass[v];
    }
    for (const ContactPlane& p : planes_) {
        // Entry (3i + r, 3i + d) follows (3i + d, 3i + d) by r - d in column 3i + d.
        const std::array<int32_t, 3>& diagonal = diagonal_slots_[dof_of_vertex_[p.vertex]];
        const Eigen::Matrix3d block = plane_stiffness_ * rest_.vertex_mass[p.vertex] * p.normal * p.normal.transpose();
        for (int d = 0; d < 3; ++d)
            for (int r = 0; r < 3; ++r) a[diagonal[d] - d + r] += block(r, d);
    }
}

void ImplicitSolver::set_contact_planes(std::vector<ContactPlane> planes, double stiffness)
{
    if (!(stiffness >= 0)) throw Error("contact planes: stiffness must be >= 0");
    std::erase_if(planes, [&](const ContactPlane& p) {
        if (p.vertex < 0 || p.vertex >= mesh_.vertex_count()) throw Error("contact planes: vertex out of range");
        return dof_of_vertex_[p.vertex] < 0;
    });
    planes_ = std::move(planes);
    plane_stiffness_ = stiffness;
}

double ImplicitSolver::plane_depth(const ContactPlane& p, const std::vector<Vec3>& x) const
{
    return std::max(0.0, p.offset - p.normal.dot(x[p.vertex]));
}

double ImplicitSolver::potential(const std::vector<Vec3>& x) const
{
    const Target& tg = *target_;
    double inertia = 0, elastic = 0;
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
        if (dof_of_vertex_[v] >= 0) inertia += 0.5 * rest_.vertex_mass[v] * (x[v] - tg.x_hat[v]).squaredNorm();
    const auto& tris = mesh_.triangles;
    for (std::size_t t = 0; t < tris.size(); ++t)
        elastic += membrane_energy_value(x[tris[t][0]], x[tris[t][1]], x[tris[t][2]], rest_.triangles[t], material_);
    for (std::size_t h = 0; h < rest_.hinges.size(); ++h) {
        const auto& v = rest_.hinges[h].v;
        elastic += bending_energy_value(x[v[0]], x[v[1]], x[v[2]], x[v[3]], rest_.hinge_rest[h], hinge_bending(h));
    }
    double damping = 0;
    if (material_.damping > 0) {
        Eigen::VectorXd d(3 * free_vertices_);
        for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
            if (dof_of_vertex_[v] >= 0) d.segment<3>(3 * dof_of_vertex_[v]) = x[v] - tg.x_ref[v];
        damping = 0.5 * tg.h * material_.damping * d.dot(multiply_symmetric(damping_stiffness_, d));
    }
    double contact = 0;
    for (const ContactPlane& p : planes_) {
        const double depth = plane_depth(p, x);
        contact += 0.5 * plane_stiffness_ * rest_.vertex_mass[p.vertex] * depth * depth;
    }
    return inertia + tg.h * tg.h * elastic + damping + contact;
}

void ImplicitSolver::set_pin_targets(std::vector<std::pair<int32_t, Vec3>> targets)
{
    for (const auto& [v, p] : targets) {
        if (v < 0 || v >= mesh_.vertex_count() || !pinned_mask_[v])
            throw Error("set_pin_targets: vertex " + std::to_string(v) + " is not a pinned vertex of the cloth");
        if (!p.allFinite()) throw Error("set_pin_targets: vertex " + std::to_string(v) + ": the target is not finite");
    }
    pin_targets_ = std::move(targets);
}

void ImplicitSolver::assemble(const ClothState& state, double dt, const Vec3& gravity)
{
    if (!(dt > 0)) throw Error("time step must be > 0");
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
        if (!state.x[v].allFinite() || !state.v[v].allFinite())
            throw Error("vertex " + std::to_string(v) + ": " + (state.x[v].allFinite() ? "velocity" : "position") +
                        " is not finite at the start of the step");
    Target& tg = *target_;
    const std::size_t n = state.x.size();
    const bool bdf2 = options_.integrator == Integrator::BDF2 && !state.x_previous.empty();
    tg.h = bdf2 ? 2.0 * dt / 3.0 : dt;
    tg.x_ref.resize(n);
    tg.x_hat.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
        const Vec3 x_ref = bdf2 ? Vec3((4.0 * state.x[v] - state.x_previous[v]) / 3.0) : state.x[v];
        const Vec3 v_bar = bdf2 ? Vec3((4.0 * state.v[v] - state.v_previous[v]) / 3.0) : state.v[v];
        tg.x_ref[v] = x_ref;
        tg.x_hat[v] = x_ref + tg.h * v_bar + tg.h * tg.h * gravity;
    }
    tg.dt = dt;
    x_ = state.x;
    for (const auto& [v, p] : pin_targets_) x_[v] = p;
    guess_.resize(n);
    for (std::size_t v = 0; v < n; ++v) guess_[v] = dt * state.v[v];
    iterations_ = 0;
    linear_.reset_counters();
    evaluate(x_, true);
    if (material_.damping > 0)
        std::copy(stiffness_.data(), stiffness_.data() + stiffness_.size(), damping_stiffness_.valuePtr());
}

Eigen::VectorXd ImplicitSolver::potential_gradient(const std::vector<Vec3>& x) const
{
    const Target& tg = *target_;
    Eigen::VectorXd grad = tg.h * tg.h * gradient_;
    Eigen::VectorXd offset(3 * free_vertices_);  // x - x_ref over free DOFs
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v) {
        const int32_t i = dof_of_vertex_[v];
        if (i < 0) continue;
        grad.segment<3>(3 * i) += rest_.vertex_mass[v] * (x[v] - tg.x_hat[v]);
        offset.segment<3>(3 * i) = x[v] - tg.x_ref[v];
    }
    if (material_.damping > 0) grad += tg.h * material_.damping * multiply_symmetric(damping_stiffness_, offset);
    for (const ContactPlane& p : planes_)
        grad.segment<3>(3 * dof_of_vertex_[p.vertex]) -=
            (plane_stiffness_ * rest_.vertex_mass[p.vertex] * plane_depth(p, x)) * p.normal;
    return grad;
}

Eigen::VectorXd ImplicitSolver::incremental_gradient(const std::vector<Vec3>& x)
{
    evaluate(x, false);
    return potential_gradient(x);
}

void ImplicitSolver::solve()
{
    const Target& tg = *target_;
    const double h2 = tg.h * tg.h, h_alpha = tg.h * material_.damping;
    for (int32_t it = 0; it < options_.newton_iterations; ++it) {
        if (it > 0) evaluate(x_, true);
        const Eigen::VectorXd grad = potential_gradient(x_);
        // System matrix: M + h^2 K(x) + h alpha K0, in place in matrix_.
        write_system(h2, h_alpha);
        Eigen::VectorXd dx;
        try {
            if (it == 0 && !guess_.empty()) {
                Eigen::VectorXd g(3 * free_vertices_);
                for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
                    if (dof_of_vertex_[v] >= 0) g.segment<3>(3 * dof_of_vertex_[v]) = guess_[v];
                dx = linear_.solve(matrix_, -grad, g);
            } else {
                dx = linear_.solve(matrix_, -grad);
            }
        } catch (const NotPositiveDefinite& e) {
            throw NotPositiveDefinite(describe_column(e.column()) +
                                          ": the system matrix is not positive definite there (" + e.what() + ")",
                                      e.column());
        }
        ++iterations_;

        double step = 1.0;
        if (options_.newton_iterations > 1) {
            // Backtracking on Phi: dx is a descent direction (the matrix is
            // SPD; a PCG solution from 0 has grad . dx < 0 too). Without a
            // sufficient decrease the smallest step is taken.
            const std::optional<Backtracked> found = backtrack(dx, potential(x_), grad.dot(dx));
            step = found ? found->step : std::ldexp(1.0, -(MAX_LINE_SEARCH_HALVINGS + 1));
        }
        double moved = 0;
        for (int32_t v = 0; v < mesh_.vertex_count(); ++v) {
            const int32_t i = dof_of_vertex_[v];
            if (i < 0) continue;
            x_[v] += step * dx.segment<3>(3 * i);
            moved = std::max(moved, step * dx.segment<3>(3 * i).lpNorm<Eigen::Infinity>());
            if (!x_[v].allFinite())
                throw Error("vertex " + std::to_string(v) + ": the solve moved it to a position that is not finite");
        }
        if (moved <= options_.newton_tolerance) break;
    }
}

ImplicitSolver::Relaxation ImplicitSolver::relax(std::span<const Vec3> held)
{
    if (held.size() != x_.size()) throw Error("relax: one direction per vertex expected");
    const Target& tg = *target_;
    Relaxation r;
    evaluate(x_, true);
    const Eigen::VectorXd grad = potential_gradient(x_);
    write_system(tg.h * tg.h, tg.h * material_.damping);
    std::vector<Vec3> directions(free_vertices_, Vec3::Zero());
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
        if (dof_of_vertex_[v] >= 0) directions[dof_of_vertex_[v]] = held[v];
    if (filtered_.nonZeros() != matrix_.nonZeros()) filtered_ = matrix_;
    filter_block_system(matrix_, directions, filtered_);
    Eigen::VectorXd rhs = -grad;
    filter_vector(directions, rhs);
    try {
        filtered_solver_.factorize(filtered_);
    } catch (const NotPositiveDefinite& e) {
        throw NotPositiveDefinite(describe_column(e.column()) +
                                      ": the relaxation's filtered matrix is not positive definite there (" + e.what() +
                                      ")",
                                  e.column());
    }
    Eigen::VectorXd dx = filtered_solver_.solve(rhs);
    filter_vector(directions, dx);
    r.potential_before = r.potential_after = potential(x_);
    const double slope = grad.dot(dx);
    if (!(slope < 0)) return r;
    if (const std::optional<Backtracked> found = backtrack(dx, r.potential_before, slope)) {
        for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
            if (dof_of_vertex_[v] >= 0) x_[v] += found->step * dx.segment<3>(3 * dof_of_vertex_[v]);
        r.step = found->step;
        r.potential_after = found->potential;
    }
    return r;
}

std::optional<ImplicitSolver::Backtracked> ImplicitSolver::backtrack(const Eigen::VectorXd& dx, double phi0,
                                                                     double slope) const
{
    std::vector<Vec3> trial = x_;
    double step = 1.0;
    for (int k = 0; k <= MAX_LINE_SEARCH_HALVINGS; ++k, step *= 0.5) {
        for (int32_t v = 0; v < mesh_.vertex_count(); ++v)
            if (dof_of_vertex_[v] >= 0) trial[v] = x_[v] + step * dx.segment<3>(3 * dof_of_vertex_[v]);
        const double phi = potential(trial);
        if (phi <= phi0 + ARMIJO_FRACTION * step * slope) return Backtracked{step, phi};
    }
    return std::nullopt;
}

void ImplicitSolver::commit(ClothState& state)
{
    const Target& tg = *target_;
    state.x_previous = state.x;
    state.v_previous = state.v;
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v) {
        if (dof_of_vertex_[v] < 0) {
            // A pinned vertex: still, or where its drag took it.
            state.v[v] = (x_[v] - state.x[v]) / tg.dt;
            state.x[v] = x_[v];
            continue;
        }
        state.v[v] = (x_[v] - tg.x_ref[v]) / tg.h;
        state.x[v] = x_[v];
    }
}

EnergyReport ImplicitSolver::committed_energy(std::span<const Vec3> x, const ClothState& start,
                                              const Vec3& gravity) const
{
    if (x.size() != start.x.size()) throw Error("committed_energy: one position per vertex expected");
    const Target& tg = *target_;
    ClothState end;
    end.x = start.x;
    end.v.assign(start.x.size(), Vec3::Zero());
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v) {
        if (dof_of_vertex_[v] < 0) continue;
        end.x[v] = x[v];
        end.v[v] = (x[v] - tg.x_ref[v]) / tg.h;
    }
    return energy(end, gravity);
}

EnergyReport ImplicitSolver::energy(const ClothState& state, const Vec3& gravity) const
{
    EnergyReport e;
    const auto& x = state.x;
    const auto& tris = mesh_.triangles;
    for (std::size_t t = 0; t < tris.size(); ++t)
        e.membrane += membrane_energy_value(x[tris[t][0]], x[tris[t][1]], x[tris[t][2]], rest_.triangles[t], material_);
    for (std::size_t h = 0; h < rest_.hinges.size(); ++h) {
        const auto& v = rest_.hinges[h].v;
        e.bending += bending_energy_value(x[v[0]], x[v[1]], x[v[2]], x[v[3]], rest_.hinge_rest[h], hinge_bending(h));
    }
    for (int32_t v = 0; v < mesh_.vertex_count(); ++v) {
        e.gravity -= rest_.vertex_mass[v] * gravity.dot(x[v]);
        e.kinetic += 0.5 * rest_.vertex_mass[v] * state.v[v].squaredNorm();
    }
    return e;
}

} // namespace finesse
