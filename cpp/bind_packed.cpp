// Bindings of the packed kernels (cpp/packed.hpp) into armangle._core: the one-pose feasible
// sets as two flat arrays, the limit-avoiding arm angle and a capability map's values. The
// batch entries (avoiding_range, capability_range) split their poses over `threads` threads
// (cpp/parallel.hpp; 0: the default), at least parallel::MIN_POSES_PER_THREAD each, GIL released.
#include <nanobind/nanobind.h>

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "bind_numpy.hpp"
#include "bind_pack.hpp"
#include "packed.hpp"
#include "parallel.hpp"

namespace armangle {

void register_packed(nb::module_& m) {
    if (_import_array() < 0) throw nb::python_error();
    m.attr("LIMIT_PACK_SIZE") = packed::LIMIT_PACK_SIZE;
    m.attr("FLAT_FIXED") = packed::FLAT_FIXED;
    m.attr("INT_FIXED") = packed::INT_FIXED;
    m.attr("MID_PACK_SIZE") = packed::MID_PACK_SIZE;
    m.attr("MAX_INTERVALS") = packed::MAX_INTERVALS;
    m.attr("ONE_SIZES") = nb::make_tuple(packed::ONE_SIZES[0], packed::ONE_SIZES[1], packed::ONE_SIZES[2],
                                         packed::ONE_SIZES[3]);

    m.def(
        "feasible_flat",
        [](nb::handle pose_h, nb::handle pack_h, int g_lo, int g_hi, double bend) {
            const char* fn = "feasible_flat";
            // A float64 array is read through numpy's C API (most calls); anything else is
            // converted as the batch entries convert it.
            NpIn<double, 2> pose_c;
            NpIn<double, 1> pack_c;
            View<const double, 2> pv;
            View<const double, 1> kv;
            if (!f64_view<2>(pose_h.ptr(), {-1, -1}, &pv)) {
                if (!nb::try_cast(pose_h, pose_c)) throw nb::type_error("feasible_flat: pose must be a float64 array (4, 4)");
                pv = view(pose_c);
            }
            if (!f64_view<1>(pack_h.ptr(), {-1}, &kv)) {
                if (!nb::try_cast(pack_h, pack_c)) throw nb::type_error("feasible_flat: pack must be a float64 vector");
                kv = view(pack_c);
            }
            if (pv.shape[0] != 4 || pv.shape[1] != 4)
                throw std::invalid_argument("feasible_flat: pose must have shape (4, 4), got (" +
                                            std::to_string(pv.shape[0]) + ", " + std::to_string(pv.shape[1]) + ")");
            if (!(0 <= g_lo && g_lo <= g_hi && g_hi <= 2))
                throw std::invalid_argument("feasible_flat: g_lo, g_hi must satisfy 0 <= g_lo <= g_hi <= 2");
            constexpr idx need = ik::PLANE_PACK_SIZE + packed::LIMIT_PACK_SIZE;
            if (kv.shape[0] < need)
                throw std::invalid_argument(std::string(fn) + ": pack must have at least " + std::to_string(need) +
                                            " entries, got " + std::to_string(kv.shape[0]));
            double local[need];
            const double* p = kv.data;
            if (kv.stride[0] != 1) {
                for (idx i = 0; i < need; ++i) local[i] = kv(i);
                p = local;
            }
            packed::Flat res;
            {
                nb::gil_scoped_release release;
                packed::feasible_flat(pv, p, g_lo, g_hi, res, bend);
            }
            const npy_intp df[1] = {static_cast<npy_intp>(res.f_size())};
            const npy_intp dn[1] = {static_cast<npy_intp>(res.n_size())};
            nb::object f = new_np<1>(df, NPY_DOUBLE);
            nb::object n = new_np<1>(dn, NPY_INT64);
            std::memcpy(np_data<double>(f), res.f, sizeof(double) * res.f_size());
            std::memcpy(np_data<std::int64_t>(n), res.n, sizeof(std::int64_t) * res.n_size());
            return nb::make_tuple(f, n);
        },
        nb::arg("pose"), nb::arg("pack"), nb::arg("g_lo"), nb::arg("g_hi"),
        nb::arg("bend") = std::numeric_limits<double>::quiet_NaN(),
        "The feasible sets of one pose (4, 4) for GC4 g_lo..g_hi-1 as two flat arrays (f, n): "
        "float64 roots (2, 6, 8), singular (2, 4), then intervals (8, K, 2) from FLAT_FIXED; int64 "
        "status (WINDOW_BIT or-ed in for a pose in a window with no bend given; bend: the "
        "window's bend [rad]), K, merged count (8), theta4_ok (8), bits (2, 2, 6), degenerate (2, 2), then "
        "binding (8, K, 2) from INT_FIXED. pack: the plane's entries of the arm pack, then "
        "pack_limits.");

    m.def(
        "avoiding_range",
        [](NpIn<double, 3> pose, NpIn<double, 1> pack, NpIn<std::int64_t, 1> gcs, NpOut<double, 2> psi_star,
           NpOut<double, 2> psi_feasible, NpOut<std::int64_t, 1> status, long long threads) {
            const char* fn = "avoiding_range";
            const int nt = parallel::thread_count(threads, fn);
            check_shape(pose, {-1, 4, 4}, fn, "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            check_shape(gcs, {n}, fn, "gcs");
            check_shape(psi_star, {n, 8}, fn, "psi_star");
            check_shape(psi_feasible, {n, 8}, fn, "psi_feasible");
            check_shape(status, {n}, fn, "status");
            const View<const std::int64_t, 1> g = view(gcs);
            for (idx i = 0; i < n; ++i)
                if (g(i) < -1 || g(i) > 7) throw std::invalid_argument("avoiding_range: gcs must be in -1..7");
            PackRef p(pack, ik::PLANE_PACK_SIZE + packed::LIMIT_PACK_SIZE + packed::MID_PACK_SIZE, fn);
            const auto pv = view(pose);
            const auto sv = view(psi_star), fv = view(psi_feasible);
            const auto tv = view(status);
            nb::gil_scoped_release release;
            parallel::parallel_for(n, nt, parallel::MIN_POSES_PER_THREAD, [&](idx a, idx b) {
                packed::avoiding_range(pv.rows(a, b), p.data, g.rows(a, b), sv.rows(a, b), fv.rows(a, b),
                                       tv.rows(a, b));
            });
        },
        nb::arg("pose"), nb::arg("pack"), nb::arg("gcs"), nb::arg("psi_star"), nb::arg("psi_feasible"),
        nb::arg("status"), nb::arg("threads") = 0,
        "The limit-avoiding arm angle of poses (n, 4, 4) for GC indices gcs (n,), -1 for all 8: "
        "psi* and the nearest feasible member into psi_star, psi_feasible (n, 8), statuses into "
        "status (n,), split over threads threads (0: the default). pack: the feasible pack then the "
        "mid-range rotations (18).");

    m.def(
        "avoiding_one",
        [](NpIn<double, 2> pose, NpIn<double, 1> pack, int gc) {
            const char* fn = "avoiding_one";
            check_shape(pose, {4, 4}, fn, "pose");
            if (gc < 0 || gc > 7) throw std::invalid_argument("avoiding_one: gc must be in 0..7");
            PackRef p(pack, ik::PLANE_PACK_SIZE + packed::LIMIT_PACK_SIZE + packed::MID_PACK_SIZE, fn);
            packed::AvoidOne r;
            {
                nb::gil_scoped_release release;
                r = packed::avoiding_one(view(pose), p.data, gc);
            }
            return nb::make_tuple(r.status, r.psi);
        },
        nb::arg("pose"), nb::arg("pack"), nb::arg("gc"),
        "avoiding_range of one pose (4, 4) and GC index gc: (status, the feasible limit-avoiding "
        "arm angle [rad], NaN where the set is empty).");

    m.def(
        "capability_range",
        [](NpIn<double, 3> pose, NpIn<double, 1> pack, NpOut<std::int64_t, 2> count, NpOut<double, 2> measure,
           NpOut<double, 2> largest, NpOut<double, 2> value, long long threads) {
            const char* fn = "capability_range";
            const int nt = parallel::thread_count(threads, fn);
            check_shape(pose, {-1, 4, 4}, fn, "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            check_shape(count, {n, 8}, fn, "count");
            check_shape(measure, {n, 8}, fn, "measure");
            check_shape(largest, {n, 8}, fn, "largest");
            check_shape(value, {n, 8}, fn, "value");
            PackRef p(pack, ik::PLANE_PACK_SIZE + packed::LIMIT_PACK_SIZE + packed::MID_PACK_SIZE, fn);
            const auto pv = view(pose);
            const auto cv = view(count);
            const auto mv = view(measure), lv = view(largest), vv = view(value);
            nb::gil_scoped_release release;
            parallel::parallel_for(n, nt, parallel::MIN_POSES_PER_THREAD, [&](idx a, idx b) {
                packed::capability_range(pv.rows(a, b), p.data, cv.rows(a, b), mv.rows(a, b), lv.rows(a, b),
                                         vv.rows(a, b));
            });
        },
        nb::arg("pose"), nb::arg("pack"), nb::arg("count"), nb::arg("measure"), nb::arg("largest"),
        nb::arg("value"), nb::arg("threads") = 0,
        "Per pose of (n, 4, 4) and GC what a capability map stores, into count, measure, largest, "
        "value (n, 8): intervals, feasible measure [rad], longest arc [rad] and the mean trace "
        "objective at the limit-avoiding feasible arm angle (NaN where empty), split over threads "
        "threads (0: the default). pack: as avoiding_range's.");
}

}  // namespace armangle
