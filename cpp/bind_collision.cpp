// Bindings of the certified collision-free sets (cpp/collision.hpp) into armangle._core: one
// pose (collision_free_one) and a batch of poses (collision_free_batch, split over `threads`
// threads, at least MIN_COLLISION_POSES_PER_THREAD poses each), the GIL released around the
// work, and the loop's constants (collision_constants). The scene arrives as the tuple of
// armangle.collision.model.native_scene (read field by field, through the arrays' strides).
#include <nanobind/stl/string.h>

#include <Python.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind.hpp"
#include "bind_args.hpp"
#include "bind_pack.hpp"
#include "collision.hpp"
#include "parallel.hpp"

namespace armangle {

namespace {

using I8 = std::int8_t;
using I64 = std::int64_t;

// Poses per thread, at least: a pose's covering takes ~20-500 us, a thread ~25 us to start.
constexpr idx MIN_COLLISION_POSES_PER_THREAD = 4;
constexpr std::size_t SCENE_FIELDS = 14;

[[noreturn]] void bad(const std::string& fn, const std::string& msg) { bad_arg(fn, msg); }

template <class T, std::size_t N>
NpIn<T, N> field(nb::handle h, const std::array<idx, N>& ext, const char* fn, const char* name, const char* dtype) {
    return array_arg<T, N>(h, ext, fn, name, dtype, false);  // the scene's arrays are made exact
}

// The scene tuple and the arrays its views read (kept alive while they are used).
struct SceneIn {
    NpIn<I64, 1> frame, npts, vstart;
    NpIn<double, 3> ends, box_inverse;
    NpIn<double, 1> radius, rho;
    NpIn<I64, 2> pairs;
    NpIn<I8, 1> kind;
    NpIn<double, 2> half, verts;
    NpIn<std::int32_t, 1> adj_start, adj;
    collision::Scene s;
};

void scene_of(nb::handle h, const char* fn, SceneIn& in) {
    if (!PyTuple_Check(h.ptr()) || static_cast<std::size_t>(PyTuple_GET_SIZE(h.ptr())) != SCENE_FIELDS)
        bad(fn, "scene must be the tuple of armangle.collision.model.native_scene (" + std::to_string(SCENE_FIELDS) +
                    " fields)");
    const nb::tuple t = nb::borrow<nb::tuple>(h);
    in.frame = field<I64, 1>(t[0], {-1}, fn, "scene.frame", "int64");
    const idx nb_ = static_cast<idx>(in.frame.shape(0));
    in.npts = field<I64, 1>(t[1], {nb_}, fn, "scene.npts", "int64");
    in.ends = field<double, 3>(t[2], {nb_, 8, 3}, fn, "scene.ends", "float64");
    in.radius = field<double, 1>(t[3], {nb_}, fn, "scene.radius", "float64");
    in.rho = field<double, 1>(t[4], {nb_}, fn, "scene.rho", "float64");
    in.pairs = field<I64, 2>(t[5], {-1, 2}, fn, "scene.pairs", "int64");
    const idx np_ = static_cast<idx>(in.pairs.shape(0));
    in.kind = field<I8, 1>(t[6], {np_}, fn, "scene.kind", "int8");
    in.box_inverse = field<double, 3>(t[7], {nb_, 4, 4}, fn, "scene.box_inverse", "float64");
    in.half = field<double, 2>(t[8], {nb_, 3}, fn, "scene.half", "float64");
    in.verts = field<double, 2>(t[9], {-1, 3}, fn, "scene.verts", "float64");
    in.vstart = field<I64, 1>(t[10], {nb_ + 1}, fn, "scene.vstart", "int64");
    const double eps = PyFloat_AsDouble(t[11].ptr());
    if (eps == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        bad(fn, "scene.gjk_eps must be a number");
    }
    const idx nv0 = static_cast<idx>(in.verts.shape(0));
    in.adj_start = field<std::int32_t, 1>(t[12], {nv0 + 1}, fn, "scene.adj_start", "int32");
    in.adj = field<std::int32_t, 1>(t[13], {-1}, fn, "scene.adj", "int32");
    collision::Scene& s = in.s;
    s.frame = view(in.frame);
    s.npts = view(in.npts);
    s.ends = view(in.ends);
    s.radius = view(in.radius);
    s.rho = view(in.rho);
    s.pairs = view(in.pairs);
    s.kind = view(in.kind);
    s.box_inverse = view(in.box_inverse);
    s.half = view(in.half);
    s.verts = view(in.verts);
    s.vstart = view(in.vstart);
    s.gjk_eps = eps;
    s.adj_start = view(in.adj_start);
    s.adj = view(in.adj);
    const idx nv = static_cast<idx>(in.verts.shape(0));
    for (idx b = 0; b < nb_; ++b) {
        if (s.frame(b) < 0 || s.frame(b) > collision::WORLD_FRAME)
            bad(fn, "scene.frame must hold frames 0..8, got " + std::to_string(s.frame(b)));
        if (s.npts(b) < 1 || s.npts(b) > 8) bad(fn, "scene.npts must be 1..8, got " + std::to_string(s.npts(b)));
        if (s.vstart(b) < 0 || s.vstart(b) > s.vstart(b + 1) || s.vstart(b + 1) > nv)
            bad(fn, "scene.vstart must rise within 0.." + std::to_string(nv));
    }
    if (in.verts.shape(0) > 0 && in.verts.stride(0) != 3) bad(fn, "scene.verts must be C-contiguous");
    // the adjacency: contiguous, rising offsets within the list, neighbours within their body
    const idx na = static_cast<idx>(in.adj.shape(0));
    if ((na > 0 && in.adj.stride(0) != 1) || in.adj_start.stride(0) != 1)
        bad(fn, "scene.adj_start and scene.adj must be contiguous");
    if (s.adj_start(0) < 0 || s.adj_start(nv) != na) bad(fn, "scene.adj_start must run from 0.. to len(scene.adj)");
    for (idx b = 0; b < nb_; ++b)
        for (idx r = s.vstart(b); r < s.vstart(b + 1); ++r) {
            if (s.adj_start(r) > s.adj_start(r + 1)) bad(fn, "scene.adj_start must not fall");
            for (idx e = s.adj_start(r); e < s.adj_start(r + 1); ++e)
                if (s.adj(e) < 0 || s.adj(e) >= s.vstart(b + 1) - s.vstart(b))
                    bad(fn, "scene.adj must index vertices of the same body");
        }
    for (idx p = 0; p < np_; ++p) {
        const I64 i = s.pairs(p, 0), j = s.pairs(p, 1);
        if (i < 0 || i >= nb_ || j < 0 || j >= nb_) bad(fn, "scene.pairs must index the bodies");
        const I8 k = s.kind(p);
        if (k < collision::PAIR_CAPSULES || k > collision::PAIR_CONVEX) bad(fn, "scene.kind must be 0, 1 or 2");
        if (k == collision::PAIR_CONVEX && !collision::HAVE_GJK)
            bad(fn, "convex pairs need cpp/gjk.hpp, which this build lacks");
        if (k == collision::PAIR_CONVEX && (s.vstart(i) == s.vstart(i + 1) || s.vstart(j) == s.vstart(j + 1)))
            bad(fn, "a convex pair's bodies need vertices (scene.verts)");
    }
}

double number(double v, const char* fn, const char* name) {
    if (!std::isfinite(v) || v < 0.0) bad(fn, std::string(name) + " must be a finite number >= 0");
    return v;
}

// (free (n, 8, W, 2) NaN-padded, count (n, 8), evals (n, 8)) of the covering's output.
nb::tuple results(const std::vector<std::vector<double>>& free, Buf<I64, 2>& evals, idx n, bool one) {
    idx width = 1;
    for (const auto& f : free) width = std::max<idx>(width, static_cast<idx>(f.size() / 2));
    View<double, 4> fv;
    View<I64, 2> cv, ev;
    nb::object fo, co, eo;
    if (one) {
        View<double, 3> f3;
        View<I64, 1> c1, e1;
        fo = nb::cast(new_array<double, 3>({8, width, 2}, &f3));
        co = nb::cast(new_array<I64, 1>({8}, &c1));
        eo = nb::cast(new_array<I64, 1>({8}, &e1));
        const idx fe[4] = {1, 8, width, 2}, fs[4] = {0, f3.stride[0], f3.stride[1], f3.stride[2]};
        fv = View<double, 4>(f3.data, fe, fs);
        const idx ce[2] = {1, 8}, cs[2] = {0, 1};
        cv = View<I64, 2>(c1.data, ce, cs);
        ev = View<I64, 2>(e1.data, ce, cs);
    } else {
        fo = nb::cast(new_array<double, 4>({n, 8, width, 2}, &fv));
        co = nb::cast(new_array<I64, 2>({n, 8}, &cv));
        eo = nb::cast(new_array<I64, 2>({n, 8}, &ev));
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (idx i = 0; i < n; ++i) {
        for (idx k = 0; k < 8; ++k) {
            const auto& f = free[static_cast<std::size_t>(8 * i + k)];
            const idx c = static_cast<idx>(f.size() / 2);
            cv(i, k) = c;
            ev(i, k) = evals.v(i, k);
            for (idx r = 0; r < width; ++r) {
                fv(i, k, r, 0) = r < c ? f[static_cast<std::size_t>(2 * r)] : nan;
                fv(i, k, r, 1) = r < c ? f[static_cast<std::size_t>(2 * r + 1)] : nan;
            }
        }
    }
    return nb::make_tuple(fo, co, eo);
}

void check_intervals(const View<const double, 4>& iv, const View<const I64, 2>& count, const char* fn) {
    for (idx i = 0; i < count.shape[0]; ++i)
        for (idx k = 0; k < 8; ++k)
            if (count(i, k) < 0 || count(i, k) > iv.shape[2])
                bad(fn, "count must be 0.." + std::to_string(iv.shape[2]) + ", got " + std::to_string(count(i, k)));
}

}  // namespace

void register_collision(nb::module_& m) {
    m.def(
        "collision_free_one",
        [](NpIn<double, 2> pose, NpIn<double, 3> intervals, NpIn<I64, 1> count, NpIn<double, 1> pack,
           nb::handle scene, double clearance, double tol) {
            const char* fn = "collision_free_one";
            need_shape(pose, std::array<idx, 2>{4, 4}, fn, "pose");
            need_shape(intervals, std::array<idx, 3>{8, -1, 2}, fn, "intervals");
            need_shape(count, std::array<idx, 1>{8}, fn, "count");
            const PackRef pk(pack, ik::PACK_SIZE, fn);
            SceneIn sc;
            scene_of(scene, fn, sc);
            number(clearance, fn, "clearance");
            if (!(number(tol, fn, "tol") > 0.0)) bad(fn, "tol must be > 0");
            const View<const double, 2> p2 = view(pose);
            const View<const double, 3> i3 = view(intervals);
            const View<const I64, 1> c1 = view(count);
            const idx pe[3] = {1, 4, 4}, ps[3] = {0, p2.stride[0], p2.stride[1]};
            const idx ie[4] = {1, 8, i3.shape[1], 2}, is[4] = {0, i3.stride[0], i3.stride[1], i3.stride[2]};
            const idx ce[2] = {1, 8}, cs[2] = {0, c1.stride[0]};
            const View<const double, 3> pv(p2.data, pe, ps);
            const View<const double, 4> iv(i3.data, ie, is);
            const View<const I64, 2> cv(c1.data, ce, cs);
            check_intervals(iv, cv, fn);
            std::vector<std::vector<double>> free(8);
            Buf<I64, 2> evals({1, 8});
            {
                nb::gil_scoped_release release;
                const collision::Arm arm(pk.data);
                collision::cover_range(pv, iv, cv, arm, sc.s, clearance, tol, free, evals.v, 0, 1);
            }
            return results(free, evals, 1, true);
        },
        nb::arg("pose"), nb::arg("intervals"), nb::arg("count"), nb::arg("pack"), nb::arg("scene"),
        nb::arg("clearance"), nb::arg("tol"),
        "The certified collision-free sets of one pose (4, 4) from its feasible intervals (8, K, 2) "
        "and counts (8,) (a GC with count 0 is not computed), the arm's pack (ik's layout) and the "
        "scene tuple: (free (8, W, 2) NaN-padded, count (8,), evaluations (8,)).");

    m.def(
        "collision_free_batch",
        [](NpIn<double, 3> pose, NpIn<double, 4> intervals, NpIn<I64, 2> count, NpIn<double, 1> pack,
           nb::handle scene, double clearance, double tol, long long threads) {
            const char* fn = "collision_free_batch";
            const int nt = parallel::thread_count(threads, fn);
            const idx n = static_cast<idx>(pose.shape(0));
            need_shape(pose, std::array<idx, 3>{n, 4, 4}, fn, "pose");
            need_shape(intervals, std::array<idx, 4>{n, 8, -1, 2}, fn, "intervals");
            need_shape(count, std::array<idx, 2>{n, 8}, fn, "count");
            const PackRef pk(pack, ik::PACK_SIZE, fn);
            SceneIn sc;
            scene_of(scene, fn, sc);
            number(clearance, fn, "clearance");
            if (!(number(tol, fn, "tol") > 0.0)) bad(fn, "tol must be > 0");
            const auto pv = view(pose);
            const auto iv = view(intervals);
            const auto cv = view(count);
            check_intervals(iv, cv, fn);
            std::vector<std::vector<double>> free(static_cast<std::size_t>(8 * n));
            Buf<I64, 2> evals({n, 8});
            {
                nb::gil_scoped_release release;
                const collision::Arm arm(pk.data);
                parallel::parallel_for(n, nt, MIN_COLLISION_POSES_PER_THREAD, [&](idx a, idx b) {
                    collision::cover_range(pv, iv, cv, arm, sc.s, clearance, tol, free, evals.v, a, b);
                });
            }
            return results(free, evals, n, false);
        },
        nb::arg("pose"), nb::arg("intervals"), nb::arg("count"), nb::arg("pack"), nb::arg("scene"),
        nb::arg("clearance"), nb::arg("tol"), nb::arg("threads") = 0,
        "collision_free_one over poses (n, 4, 4), intervals (n, 8, K, 2), counts (n, 8), the poses "
        "split over threads threads: (free (n, 8, W, 2), count (n, 8), evaluations (n, 8)).");

    m.def(
        "collision_distances_at",
        [](NpIn<double, 2> pose, NpIn<double, 1> psi, int gc, NpIn<double, 1> pack, nb::handle scene) {
            const char* fn = "collision_distances_at";
            need_shape(pose, std::array<idx, 2>{4, 4}, fn, "pose");
            if (gc < 0 || gc > 7) bad(fn, "gc must be a GC index 0..7, got " + std::to_string(gc));
            const PackRef pk(pack, ik::PACK_SIZE, fn);
            SceneIn sc;
            scene_of(scene, fn, sc);
            const idx m = static_cast<idx>(psi.shape(0)), np_ = sc.s.pairs.shape[0];
            View<double, 2> lo, hi;
            auto lo_a = new_array<double, 2>({m, np_}, &lo);
            auto hi_a = new_array<double, 2>({m, np_}, &hi);
            const auto pv = view(pose);
            const auto sv = view(psi);
            const collision::Arm arm(pk.data);
            collision::PoseCover pc(arm, sc.s, 0.0, 1.0);
            if (pc.set_pose(pv) != ik::OK) bad(fn, "the pose has no arm plane");
            std::vector<double> l(static_cast<std::size_t>(np_)), u(static_cast<std::size_t>(np_));
            for (idx k = 0; k < m; ++k) {
                pc.distances_at(gc, sv(k), l.data(), u.data());
                for (idx p = 0; p < np_; ++p) {
                    lo(k, p) = l[static_cast<std::size_t>(p)];
                    hi(k, p) = u[static_cast<std::size_t>(p)];
                }
            }
            return nb::make_tuple(lo_a, hi_a);
        },
        nb::arg("pose"), nb::arg("psi"), nb::arg("gc"), nb::arg("pack"), nb::arg("scene"),
        "The covering's bounds (lower, upper) (m, n_pairs) [m] of every checked pair's distance at the "
        "arm angles psi (m,) of GC index gc of one pose (4, 4), for the tests.");

    m.def(
        "segment_distances",
        [](NpIn<double, 2> p1, NpIn<double, 2> q1, NpIn<double, 2> p2, NpIn<double, 2> q2) {
            const char* fn = "segment_distances";
            const idx n = static_cast<idx>(p1.shape(0));
            const NpIn<double, 2>* args[4] = {&p1, &q1, &p2, &q2};
            const char* names[4] = {"p1", "q1", "p2", "q2"};
            for (int k = 0; k < 4; ++k) need_shape(*args[k], std::array<idx, 2>{n, 3}, fn, names[k]);
            View<double, 1> ov;
            auto out = new_array<double, 1>({n}, &ov);
            const auto a = view(p1), b = view(q1), c = view(p2), d = view(q2);
            for (idx i = 0; i < n; ++i) {
                double x[4][3];
                for (int j = 0; j < 3; ++j) {
                    x[0][j] = a(i, j);
                    x[1][j] = b(i, j);
                    x[2][j] = c(i, j);
                    x[3][j] = d(i, j);
                }
                ov(i) = collision::segment_distance(x[0], x[1], x[2], x[3]);
            }
            return out;
        },
        nb::arg("p1"), nb::arg("q1"), nb::arg("p2"), nb::arg("q2"),
        "The covering's segment-segment distances (cpp/collision.hpp) of segments p1 -> q1 and p2 -> q2 "
        "(n, 3) each, for the tests.");

    m.def(
        "segment_box_distances",
        [](NpIn<double, 2> p, NpIn<double, 2> q, NpIn<double, 3> inv, NpIn<double, 2> half) {
            const char* fn = "segment_box_distances";
            const idx n = static_cast<idx>(p.shape(0));
            need_shape(p, std::array<idx, 2>{n, 3}, fn, "p");
            need_shape(q, std::array<idx, 2>{n, 3}, fn, "q");
            need_shape(inv, std::array<idx, 3>{n, 4, 4}, fn, "box_inverse");
            need_shape(half, std::array<idx, 2>{n, 3}, fn, "half");
            View<double, 1> ov;
            auto out = new_array<double, 1>({n}, &ov);
            const auto a = view(p), b = view(q), h = view(half);
            const auto m4 = view(inv);
            for (idx i = 0; i < n; ++i) {
                double x[3], y[3], hh[3], t[16];
                for (int j = 0; j < 3; ++j) {
                    x[j] = a(i, j);
                    y[j] = b(i, j);
                    hh[j] = h(i, j);
                }
                for (int r = 0; r < 16; ++r) t[r] = m4(i, r / 4, r % 4);
                ov(i) = collision::segment_box_distance(x, y, t, hh);
            }
            return out;
        },
        nb::arg("p"), nb::arg("q"), nb::arg("box_inverse"), nb::arg("half"),
        "The covering's segment-box distances (cpp/collision.hpp) of segments p -> q (n, 3) and boxes "
        "(world-to-box transforms (n, 4, 4), half extents (n, 3)), for the tests.");

    m.def("collision_constants", []() {
        nb::dict d;
        d["DISTANCE_SLACK"] = collision::DISTANCE_SLACK;
        d["FLOOR"] = collision::FLOOR;
        d["MAX_ROUNDS"] = collision::MAX_ROUNDS;
        d["RATE_SLACK"] = collision::RATE_SLACK;
        d["HAVE_GJK"] = collision::HAVE_GJK;
        d["MIN_COLLISION_POSES_PER_THREAD"] = MIN_COLLISION_POSES_PER_THREAD;
        d["SCENE_FIELDS"] = SCENE_FIELDS;
        return d;
    }, "The covering's constants (cpp/collision.hpp) and whether convex pairs are native (HAVE_GJK).");
}

}  // namespace armangle
