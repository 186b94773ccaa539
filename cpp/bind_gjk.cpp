// Bindings of the convex-hull distance (cpp/gjk.hpp) into armangle._core: hull_distance for
// one pose pair and hull_distance_batch over many, for the tests and benchmarks (the
// collision covering calls gjk::hull_distance from C++ directly).
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "bind_args.hpp"
#include "gjk.hpp"
#include "parallel.hpp"

namespace armangle {

namespace {

using Points = nb::ndarray<const double, nb::numpy, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Ints = nb::ndarray<const int, nb::numpy, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

constexpr idx MIN_QUERIES_PER_THREAD = 500;

void check_points(const Points& v, const char* fn, const char* name) {
    need_shape(v, std::array<idx, 2>{-1, 3}, fn, name);
    if (v.shape(0) < 1 || v.shape(0) > (1u << 30))
        throw std::invalid_argument(std::string(fn) + ": " + name + " must hold at least one point");
    const double* p = v.data();
    for (size_t i = 0; i < 3 * v.shape(0); ++i)
        if (!std::isfinite(p[i])) throw std::invalid_argument(std::string(fn) + ": " + name + " must be finite");
}

double check_length(double r, const char* fn, const char* name) {
    if (!(std::isfinite(r) && r >= 0.0))
        throw std::invalid_argument(std::string(fn) + ": " + name + " must be a finite number >= 0, got " +
                                    std::to_string(r));
    return r;
}

// The largest 1-norm of the points.
double reach_of(const Points& v) {
    double top = 0.0;
    const double* p = v.data();
    for (size_t i = 0; i < v.shape(0); ++i) {
        const double s = std::fabs(p[3 * i]) + std::fabs(p[3 * i + 1]) + std::fabs(p[3 * i + 2]);
        if (s > top) top = s;
    }
    return top;
}

// A hull with its optional adjacency (checked: offsets rising from 0 to len(adj), entries in range).
gjk::Hull hull_of(const Points& v, const std::optional<Ints>& start, const std::optional<Ints>& adj, const char* fn,
                  const char* name) {
    gjk::Hull h{v.data(), static_cast<int>(v.shape(0)), nullptr, nullptr, reach_of(v)};
    if (start.has_value() != adj.has_value())
        throw std::invalid_argument(std::string(fn) + ": give both or neither of " + name +
                                    "'s adjacency offsets and neighbours");
    if (!start) return h;
    const size_t n = v.shape(0);
    if (start->shape(0) != n + 1)
        throw std::invalid_argument(std::string(fn) + ": " + name + "'s adjacency offsets must have " +
                                    std::to_string(n + 1) + " entries");
    const int* s = start->data();
    const int* a = adj->data();
    const long long total = static_cast<long long>(adj->shape(0));
    if (s[0] != 0 || s[n] != total)
        throw std::invalid_argument(std::string(fn) + ": " + name + "'s adjacency offsets must run from 0 to " +
                                    std::to_string(total));
    for (size_t i = 0; i < n; ++i)
        if (s[i + 1] < s[i])
            throw std::invalid_argument(std::string(fn) + ": " + name + "'s adjacency offsets must not decrease");
    for (long long k = 0; k < total; ++k)
        if (a[k] < 0 || static_cast<size_t>(a[k]) >= n)
            throw std::invalid_argument(std::string(fn) + ": " + name + "'s neighbours must be point indices");
    h.adj_start = s;
    h.adj = a;
    return h;
}

// Rotation (row-major) and translation of a 4 x 4 pose view; false where not finite.
bool read_pose(const View<const double, 2>& T, double R[9], double t[3]) {
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            R[3 * i + j] = T(i, j);
            ok = ok && std::isfinite(R[3 * i + j]);
        }
        t[i] = T(i, 3);
        ok = ok && std::isfinite(t[i]);
    }
    return ok;
}

// Both hulls without adjacency: the plain entry (the one the covering calls), which finds the
// hulls' extents itself; else the Hull entry (report requested: the Hull entry either way).
gjk::HullDistance distance(const gjk::Hull& a, const double Ra[9], const double ta[3], double ra, const gjk::Hull& b,
                           const double Rb[9], const double tb[3], double rb, double eps, gjk::Report* report) {
    if (a.adj_start == nullptr && b.adj_start == nullptr && report == nullptr)
        return gjk::hull_distance(a.v, a.n, Ra, ta, ra, b.v, b.n, Rb, tb, rb, eps);
    return gjk::hull_distance(a, Ra, ta, ra, b, Rb, tb, rb, eps, report);
}

}  // namespace

void register_gjk(nb::module_& m) {
    m.attr("GJK_MAX_ITERATIONS") = gjk::MAX_ITERATIONS;
    m.attr("GJK_CONVERGED") = static_cast<int>(gjk::CONVERGED);
    m.attr("GJK_OVERLAP") = static_cast<int>(gjk::OVERLAP);
    m.attr("GJK_STALLED") = static_cast<int>(gjk::STALLED);
    m.attr("GJK_CAPPED") = static_cast<int>(gjk::CAPPED);
    m.def(
        "hull_distance",
        [](Points va, NpIn<double, 2> Ta, double ra, Points vb, NpIn<double, 2> Tb, double rb, double eps,
           std::optional<Ints> adj_start_a, std::optional<Ints> adj_a, std::optional<Ints> adj_start_b,
           std::optional<Ints> adj_b, bool report) -> nb::object {
            const char* fn = "hull_distance";
            check_points(va, fn, "va");
            check_points(vb, fn, "vb");
            need_shape(Ta, std::array<idx, 2>{4, 4}, fn, "Ta");
            need_shape(Tb, std::array<idx, 2>{4, 4}, fn, "Tb");
            check_length(ra, fn, "ra");
            check_length(rb, fn, "rb");
            check_length(eps, fn, "eps");
            const gjk::Hull a = hull_of(va, adj_start_a, adj_a, fn, "va");
            const gjk::Hull b = hull_of(vb, adj_start_b, adj_b, fn, "vb");
            double Ra[9], ta[3], Rb[9], tb[3];
            if (!read_pose(view(Ta), Ra, ta)) throw std::invalid_argument("hull_distance: Ta must be finite");
            if (!read_pose(view(Tb), Rb, tb)) throw std::invalid_argument("hull_distance: Tb must be finite");
            gjk::HullDistance d;
            gjk::Report r{};
            {
                nb::gil_scoped_release release;
                d = distance(a, Ra, ta, ra, b, Rb, tb, rb, eps, &r);
            }
            if (report) return nb::make_tuple(d.lower, d.upper, r.status, r.iterations);
            return nb::make_tuple(d.lower, d.upper);
        },
        nb::arg("va"), nb::arg("Ta"), nb::arg("ra"), nb::arg("vb"), nb::arg("Tb"), nb::arg("rb"),
        nb::arg("eps") = 1e-9, nb::arg("adj_start_a") = nb::none(), nb::arg("adj_a") = nb::none(),
        nb::arg("adj_start_b") = nb::none(), nb::arg("adj_b") = nb::none(), nb::arg("report") = false,
        "(lower, upper) bounds on dist(hull A, hull B) - ra - rb [m] (cpp/gjk.hpp): va, vb the points "
        "(n, 3) in each body's frame, Ta, Tb their 4 x 4 poses in the world, eps the target width "
        "upper - lower [m]. With adjacency (offsets (n + 1,) and neighbours, int32) the supports climb "
        "the hull's edges instead of scanning every point. report=True adds how the iteration ended "
        "(GJK_CONVERGED, GJK_OVERLAP, GJK_STALLED or GJK_CAPPED) and its iteration count.");
    m.def(
        "hull_distance_batch",
        [](Points va, NpIn<double, 3> Ta, double ra, Points vb, NpIn<double, 3> Tb, double rb, double eps,
           long long threads, std::optional<Ints> adj_start_a, std::optional<Ints> adj_a,
           std::optional<Ints> adj_start_b, std::optional<Ints> adj_b) {
            const char* fn = "hull_distance_batch";
            check_points(va, fn, "va");
            check_points(vb, fn, "vb");
            need_shape(Ta, std::array<idx, 3>{-1, 4, 4}, fn, "Ta");
            need_shape(Tb, std::array<idx, 3>{static_cast<idx>(Ta.shape(0)), 4, 4}, fn, "Tb");
            check_length(ra, fn, "ra");
            check_length(rb, fn, "rb");
            check_length(eps, fn, "eps");
            const int nt = parallel::thread_count(threads, fn);
            const gjk::Hull a = hull_of(va, adj_start_a, adj_a, fn, "va");
            const gjk::Hull b = hull_of(vb, adj_start_b, adj_b, fn, "vb");
            const idx n = static_cast<idx>(Ta.shape(0));
            const auto vTa = view(Ta);
            const auto vTb = view(Tb);
            View<double, 2> o;
            auto out = new_array<double, 2>({n, 2}, &o);
            {
                nb::gil_scoped_release release;
                parallel::parallel_for(n, nt, MIN_QUERIES_PER_THREAD, [&](idx first, idx stop) {
                    for (idx i = first; i < stop; ++i) {
                        double Ra[9], ta[3], Rb[9], tb[3];
                        if (!read_pose(vTa[i], Ra, ta) || !read_pose(vTb[i], Rb, tb)) {
                            o(i, 0) = o(i, 1) = NAN;
                            continue;
                        }
                        const gjk::HullDistance d = distance(a, Ra, ta, ra, b, Rb, tb, rb, eps, nullptr);
                        o(i, 0) = d.lower;
                        o(i, 1) = d.upper;
                    }
                });
            }
            return out;
        },
        nb::arg("va"), nb::arg("Ta"), nb::arg("ra"), nb::arg("vb"), nb::arg("Tb"), nb::arg("rb"),
        nb::arg("eps") = 1e-9, nb::arg("threads") = 1, nb::arg("adj_start_a") = nb::none(),
        nb::arg("adj_a") = nb::none(), nb::arg("adj_start_b") = nb::none(), nb::arg("adj_b") = nb::none(),
        "hull_distance over pose pairs Ta[i], Tb[i] (n, 4, 4): bounds (n, 2) (lower, upper) [m]; NaN "
        "where a pose is not finite. threads as the other batch entries (default 1; 0: the default).");
}

}  // namespace armangle
