// Bindings of the nearest-solution kernels (cpp/nearest.hpp, seeds.hpp, track.hpp) into
// armangle._core: the batch search over a range of poses, seeds that are their own answers,
// the one-call nearest solution of one pose, and the compiled nearest-step walk of a path.
#include <nanobind/nanobind.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind.hpp"
#include "bind_pack.hpp"
#include "certified.hpp"
#include "nearest.hpp"
#include "seeds.hpp"
#include "track.hpp"

namespace armangle {

namespace {

// A seed (7,) [rad] copied, with its DH angles (the pack's signs and offsets) and whether
// every entry is finite: what the three certified entries check and convert alike.
struct SeedDH {
    double q_m[7], dh_m[7];
    bool finite = true;
    SeedDH(View<const double, 1> seed, const double* pack) {
        for (int j = 0; j < 7; ++j) {
            finite = finite && std::isfinite(seed(j));
            q_m[j] = seed(j);
            dh_m[j] = pack[ik::SIGN + j] * seed(j) + pack[ik::OFFSET_AT + j];
        }
    }
    View<const double, 1> q() const { return View<const double, 1>(q_m, {7}); }
    View<const double, 1> dh() const { return View<const double, 1>(dh_m, {7}); }
};

// run(SeedDH) for a finite seed and a positive gap; else the answer of none (GC index -2,
// status NONFINITE).
template <class Run>
inline certified::Answer with_seed(View<const double, 1> seed, const double* pack, double gap, Run&& run) {
    const SeedDH s(seed, pack);
    if (s.finite && gap > 0.0) return run(s);
    certified::Answer r;
    for (double& v : r.q) v = NAN;
    r.gc = -2;
    r.psi = NAN;
    r.d2 = r.gap = std::numeric_limits<double>::infinity();
    r.status = plane::NONFINITE;
    return r;
}

// A one-pose entry's result: (q (7,), GC index, psi, d2, gap, status, pieces, evals).
inline nb::tuple one_answer(const certified::Answer& r, const certified::Stats& stats) {
    View<double, 1> qv;
    auto q = new_array<double, 1>({7}, &qv);
    std::memcpy(qv.data, r.q, sizeof r.q);
    return nb::make_tuple(q, r.gc, r.psi, r.d2, r.gap, r.status, stats.pieces, stats.evals);
}

}  // namespace

void register_nearest(nb::module_& m) {
    m.attr("NEAREST_GRID") = nearest::GRID;
    m.attr("REFINE_XTOL") = nearest::REFINE_XTOL;
    m.attr("REFINE_RTOL") = nearest::REFINE_RTOL;
    m.attr("REFINE_STEPS") = nearest::REFINE_STEPS;
    m.attr("REFINE_SHARE") = nearest::REFINE_SHARE;
    m.attr("NEAR_TILT") = nearest::NEAR_TILT;
    m.attr("SEED_TOL") = seeds::SEED_TOL;

    m.def(
        "nearest_range",
        [](NpIn<double, 3> pose, NpIn<double, 2> seed_q, NpIn<double, 2> seed_dh, NpIn<double, 1> pack,
           double max_d2, NpOut<double, 2> q_out, NpOut<std::int64_t, 1> gc_out, NpOut<double, 1> psi_out,
           NpOut<double, 1> d2_out, idx first, idx stop) {
            const char* fn = "nearest_range";
            check_shape(pose, {-1, 4, 4}, fn, "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            check_shape(seed_q, {n, 7}, fn, "seed_q");
            check_shape(seed_dh, {n, 7}, fn, "seed_dh");
            check_shape(q_out, {n, 7}, fn, "q_out");
            check_shape(gc_out, {n}, fn, "gc_out");
            check_shape(psi_out, {n}, fn, "psi_out");
            check_shape(d2_out, {n}, fn, "d2_out");
            if (!(0 <= first && first <= stop && stop <= n))
                throw std::invalid_argument("nearest_range: first, stop must satisfy 0 <= first <= stop <= n");
            PackRef p(pack, ik::PACK_SIZE + packed::LIMIT_PACK_SIZE, fn);
            nb::gil_scoped_release release;
            const auto [args, ja] = ik::unpack_args(p.data);
            const sweep::LimitArgs lim = packed::unpack_limits(p.data + ik::PACK_SIZE);
            nearest::nearest_range(view(pose), view(seed_q), view(seed_dh), args, lim, ja, max_d2,
                                   view(q_out), view(gc_out), view(psi_out), view(d2_out), first,
                                   stop);
        },
        nb::arg("pose"), nb::arg("seed_q"), nb::arg("seed_dh"), nb::arg("pack"), nb::arg("max_d2"),
        nb::arg("q_out"), nb::arg("gc_out"), nb::arg("psi_out"), nb::arg("d2_out"), nb::arg("first"),
        nb::arg("stop"),
        "Nearest in-limit solutions of poses first..stop-1 of (n, 4, 4) to seeds seed_q (n, 7) [rad] "
        "(seed_dh their DH angles): joints into q_out (n, 7), GC index into gc_out (-1: none within "
        "max_d2, a squared distance), arm angle into psi_out, squared distance into d2_out. pack: "
        "the arm pack (ik.pack_args) then pack_limits.");

    m.def(
        "own_seeds",
        [](NpIn<double, 3> poses, NpIn<double, 2> seeds_, NpIn<double, 2> thetas, NpIn<double, 1> pack,
           NpOut<double, 2> q, NpOut<std::int64_t, 1> gc, NpOut<double, 1> psi, NpOut<double, 1> d2) {
            const char* fn = "own_seeds";
            check_shape(poses, {-1, 4, 4}, fn, "poses");
            const idx n = static_cast<idx>(poses.shape(0));
            check_shape(seeds_, {n, 7}, fn, "seeds");
            check_shape(thetas, {n, 7}, fn, "thetas");
            check_shape(q, {n, 7}, fn, "q");
            check_shape(gc, {n}, fn, "gc");
            check_shape(psi, {n}, fn, "psi");
            check_shape(d2, {n}, fn, "d2");
            PackRef p(pack, ik::PACK_SIZE, fn);
            nb::gil_scoped_release release;
            seeds::own_seeds(view(poses), view(seeds_), view(thetas), p.data, view(q), view(gc),
                             view(psi), view(d2));
        },
        nb::arg("poses"), nb::arg("seeds"), nb::arg("thetas"), nb::arg("pack"), nb::arg("q"), nb::arg("gc"),
        nb::arg("psi"), nb::arg("d2"),
        "Where a seed (n, 7) [rad] is within the pack's limits and reaches its pose (n, 4, 4) to "
        "SEED_TOL: the seed itself at distance 0, with its arm angle and GC, written over rows of "
        "q, gc, psi, d2; thetas are the seeds' DH angles.");

    m.def(
        "nearest_packed",
        [](NpIn<double, 2> pose, NpIn<double, 1> seed_q, NpIn<double, 1> pack, double max_d2) {
            const char* fn = "nearest_packed";
            check_shape(pose, {4, 4}, fn, "pose");
            check_shape(seed_q, {7}, fn, "seed_q");
            PackRef p(pack, ik::PACK_SIZE + packed::LIMIT_PACK_SIZE, fn);
            seeds::NearestOne r;
            {
                nb::gil_scoped_release release;
                r = seeds::nearest_packed(view(pose), view(seed_q), p.data, max_d2);
            }
            View<double, 1> qv;
            auto q = new_array<double, 1>({7}, &qv);
            std::memcpy(qv.data, r.q, sizeof r.q);
            return nb::make_tuple(q, r.gc, r.psi, r.d2);
        },
        nb::arg("pose"), nb::arg("seed_q"), nb::arg("pack"), nb::arg("max_d2"),
        "The nearest solution of one pose (4, 4) to one seed (7,) [rad]: (q (7,), GC index, psi, "
        "squared distance); GC index -1 where none, -2 for a seed that is not finite. pack: the "
        "arm pack then pack_limits.");

    m.attr("CERTIFIED_GAP") = certified::DEFAULT_GAP;

    m.def(
        "nearest_certified",
        [](NpIn<double, 3> pose, NpIn<double, 2> seed_q, NpIn<double, 1> pack, double max_d2, double gap,
           NpOut<double, 2> q_out, NpOut<std::int64_t, 1> gc_out, NpOut<double, 1> psi_out, NpOut<double, 1> d2_out,
           NpOut<double, 1> gap_out, NpOut<std::int8_t, 1> status, idx first, idx stop, bool lazy) {
            const char* fn = "nearest_certified";
            check_shape(pose, {-1, 4, 4}, fn, "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            check_shape(seed_q, {n, 7}, fn, "seed_q");
            check_shape(q_out, {n, 7}, fn, "q_out");
            check_shape(gc_out, {n}, fn, "gc_out");
            check_shape(psi_out, {n}, fn, "psi_out");
            check_shape(d2_out, {n}, fn, "d2_out");
            check_shape(gap_out, {n}, fn, "gap_out");
            check_shape(status, {n}, fn, "status");
            if (!(0 <= first && first <= stop && stop <= n))
                throw std::invalid_argument("nearest_certified: first, stop must satisfy 0 <= first <= stop <= n");
            if (!(gap > 0.0))
                throw std::invalid_argument("nearest_certified: gap must be positive");
            PackRef p(pack, ik::PACK_SIZE + packed::LIMIT_PACK_SIZE, fn);
            certified::Stats stats;
            {
                nb::gil_scoped_release release;
                const View<const double, 3> poses = view(pose);
                const View<const double, 2> seeds_ = view(seed_q);
                const View<double, 2> qv = view(q_out);
                const auto gcv = view(gc_out);
                const auto psiv = view(psi_out), d2v = view(d2_out), gapv = view(gap_out);
                const auto stv = view(status);
                certified::Search search;
                search.pts.reserve(1024);
                search.heap.reserve(256);
                for (idx i = first; i < stop; ++i) {
                    const certified::Answer a = with_seed(seeds_[i], p.data, gap, [&](const SeedDH& s) {
                        return certified::certified_packed(poses[i], s.q(), s.dh(), p.data, max_d2, gap, search,
                                                           stats, lazy);
                    });
                    for (int j = 0; j < 7; ++j) qv(i, j) = a.q[j];
                    gcv(i) = a.gc;
                    psiv(i) = a.psi;
                    d2v(i) = a.d2;
                    gapv(i) = a.gap;
                    stv(i) = static_cast<std::int8_t>(a.status);
                }
            }
            return nb::make_tuple(stats.pieces, stats.evals);
        },
        nb::arg("pose"), nb::arg("seed_q"), nb::arg("pack"), nb::arg("max_d2"), nb::arg("gap"), nb::arg("q_out"),
        nb::arg("gc_out"), nb::arg("psi_out"), nb::arg("d2_out"), nb::arg("gap_out"), nb::arg("status"),
        nb::arg("first"), nb::arg("stop"), nb::arg("lazy") = true,
        "Certified nearest in-limit solutions of poses first..stop-1 of (n, 4, 4) to seeds seed_q (n, 7) [rad]: "
        "joints into q_out (n, 7) (on the limits, never past them), GC index into gc_out (-1: none within "
        "max_d2, a squared distance; -2: a seed that is not finite), arm angle, squared distance, the proven "
        "bound gap_out of (distance - global minimum) [rad] (at most `gap` unless a work cap was hit) and the "
        "plane's status; a seed within limits that reaches its pose is its own answer (gap 0). lazy=False: the "
        "search that sweeps every GC's set it reaches (the reference the lazy search is tested against). Returns "
        "(pieces bisected, points evaluated). pack: the arm pack (ik.pack_args) then pack_limits.");

    m.def(
        "nearest_certified_one",
        [](NpIn<double, 2> pose, NpIn<double, 1> seed_q, NpIn<double, 1> pack, double max_d2, double gap,
           bool lazy, double bend) {
            const char* fn = "nearest_certified_one";
            check_shape(pose, {4, 4}, fn, "pose");
            check_shape(seed_q, {7}, fn, "seed_q");
            PackRef p(pack, ik::PACK_SIZE + packed::LIMIT_PACK_SIZE, fn);
            certified::Answer r;
            certified::Stats stats;
            {
                nb::gil_scoped_release release;
                r = with_seed(view(seed_q), p.data, gap, [&](const SeedDH& s) {
                    static thread_local certified::Search search;
                    return certified::certified_packed(view(pose), s.q(), s.dh(), p.data, max_d2, gap, search, stats,
                                                       lazy, bend);
                });
            }
            if (r.window != 0 && r.status == plane::OK && std::isnan(bend)) r.status |= plane::WINDOW_BIT;
            return one_answer(r, stats);
        },
        nb::arg("pose"), nb::arg("seed_q"), nb::arg("pack"), nb::arg("max_d2"), nb::arg("gap"),
        nb::arg("lazy") = true, nb::arg("bend") = std::numeric_limits<double>::quiet_NaN(),
        "nearest_certified of one pose (4, 4) and seed (7,) [rad]: (q (7,), GC index, psi, squared distance, "
        "gap, status, pieces, evals); GC index -1 where none, -2 for a seed that is not finite or a gap <= 0. "
        "bend: for a pose in a stretched (folded) window, the plane's bend there [rad] (NaN: 0, and "
        "the status has WINDOW_BIT or-ed in).");

    m.def(
        "nearest_certified_given",
        [](NpIn<double, 2> pose, NpIn<double, 1> seed_q, NpIn<double, 1> pack, double max_d2, double gap,
           NpIn<double, 2> iv, NpIn<std::int64_t, 1> start) {
            const char* fn = "nearest_certified_given";
            check_shape(pose, {4, 4}, fn, "pose");
            check_shape(seed_q, {7}, fn, "seed_q");
            check_shape(iv, {-1, 2}, fn, "iv");
            check_shape(start, {9}, fn, "start");
            PackRef p(pack, ik::PACK_SIZE + packed::LIMIT_PACK_SIZE, fn);
            const View<const double, 2> ivv = view(iv);
            const View<const std::int64_t, 1> sv = view(start);
            const idx k = static_cast<idx>(iv.shape(0));
            std::vector<double> flat(static_cast<std::size_t>(2 * k));
            std::int64_t st[9];
            for (idx r = 0; r < k; ++r) {
                flat[2 * r] = ivv(r, 0);
                flat[2 * r + 1] = ivv(r, 1);
                if (!(std::isfinite(ivv(r, 0)) && std::isfinite(ivv(r, 1)) && ivv(r, 0) <= ivv(r, 1)))
                    throw std::invalid_argument("nearest_certified_given: iv rows must be finite lo <= hi");
            }
            for (int g = 0; g < 9; ++g) st[g] = sv(g);
            if (st[0] != 0 || st[8] != k)
                throw std::invalid_argument("nearest_certified_given: start must run from 0 to len(iv)");
            for (int g = 0; g < 8; ++g)
                if (st[g + 1] < st[g])
                    throw std::invalid_argument("nearest_certified_given: start must be non-decreasing");
            if (!(gap > 0.0)) throw std::invalid_argument("nearest_certified_given: gap must be positive");
            certified::Answer r;
            certified::Stats stats;
            {
                nb::gil_scoped_release release;
                r = with_seed(view(seed_q), p.data, gap, [&](const SeedDH& s) {
                    static thread_local certified::Search search;
                    const auto [args, ja] = ik::unpack_args(p.data);
                    const sweep::LimitArgs lim = packed::unpack_limits(p.data + ik::PACK_SIZE);
                    const certified::Given given{flat.data(), st};
                    return certified::certified_one(view(pose), s.q(), s.dh(), args, lim, ja, max_d2, gap, search,
                                                    stats, &given);
                });
            }
            return one_answer(r, stats);
        },
        nb::arg("pose"), nb::arg("seed_q"), nb::arg("pack"), nb::arg("max_d2"), nb::arg("gap"), nb::arg("iv"),
        nb::arg("start"),
        "The certified nearest solution of one pose (4, 4) to one seed (7,) [rad] over given arm-angle sets: GC "
        "g's intervals are rows start[g]..start[g+1]-1 of iv (K, 2) (sorted, disjoint, inside its joint-limit "
        "set, e.g. its collision-free part). Returns as nearest_certified_one (no seed shortcut, no grid "
        "fallback).");

    m.def(
        "walk_nearest",
        [](NpIn<double, 3> pose, NpIn<double, 1> q0, NpIn<double, 1> step, NpIn<double, 1> sign,
           NpIn<double, 1> offset, NpIn<double, 1> lower, NpIn<double, 1> upper, NpIn<double, 1> plane_pack,
           NpOut<double, 2> q_out, NpOut<double, 1> psi_out, NpOut<std::int64_t, 1> gc_out) {
            const char* fn = "walk_nearest";
            check_shape(pose, {-1, 4, 4}, fn, "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            check_shape(q0, {7}, fn, "q0");
            check_shape(step, {7}, fn, "step");
            check_shape(sign, {7}, fn, "sign");
            check_shape(offset, {7}, fn, "offset");
            check_shape(lower, {7}, fn, "lower");
            check_shape(upper, {7}, fn, "upper");
            check_shape(q_out, {n, 7}, fn, "q_out");
            check_shape(psi_out, {n}, fn, "psi_out");
            check_shape(gc_out, {n}, fn, "gc_out");
            PackRef p(plane_pack, ik::PLANE_PACK_SIZE, fn);
            nb::gil_scoped_release release;
            return track::walk_nearest(view(pose), view(q0), view(step), view(sign), view(offset),
                                       view(lower), view(upper), ik::unpack_plane(p.data), view(q_out),
                                       view(psi_out), view(gc_out));
        },
        nb::arg("pose"), nb::arg("q0"), nb::arg("step"), nb::arg("sign"), nb::arg("offset"), nb::arg("lower"),
        nb::arg("upper"), nb::arg("plane_pack"), nb::arg("q_out"), nb::arg("psi_out"), nb::arg("gc_out"),
        "Walk poses (n, 4, 4) from q0 (7,) [rad] with the nearest solution within step (7,) of the "
        "previous joints each pose: joints, arm angles and GC indices into q_out (n, 7), psi_out, "
        "gc_out; returns how many poses were reached. plane_pack: the plane's entries of the arm "
        "pack (its first PLANE_PACK_SIZE).");
}

}  // namespace armangle
