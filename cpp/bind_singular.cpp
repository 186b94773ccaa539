// Bindings of the singular-set kernels (cpp/singular.hpp), the boundary roots
// (cpp/roots.hpp) and the interval endpoints (cpp/bounds.hpp) into armangle._core: the arm
// plane of a batch of poses, midpoint_bounds, the constants, and batch entries of the small
// kernels for their parity tests.
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "bind_args.hpp"
#include "bounds.hpp"
#include "plane.hpp"
#include "roots.hpp"
#include "singular.hpp"

namespace armangle {

namespace {

// The limit fields point_ok reads, as views (the sweep's LimitArgs has more).
struct PointLimits {
    View<const double, 1> start, width, margin;
    View<const double, 2> split_start, split_width;
};

// The FeasibleArrays fields feasible_intervals reads, as views.
struct IntervalInputs {
    View<const double, 4> roots;
    View<const std::int8_t, 3> order;
    View<const std::int64_t, 2> starts, ends, count;
    View<const double, 3> points;
    View<const std::int64_t, 4> point_joints;
};

}  // namespace

void register_bounds(nb::module_& m) {
    m.def(
        "feasible_intervals",
        [](NpIn<double, 4> roots, NpIn<std::int8_t, 3> order, NpIn<std::int64_t, 2> starts,
           NpIn<std::int64_t, 2> ends, NpIn<std::int64_t, 2> count, NpIn<double, 3> points,
           NpIn<std::int64_t, 4> point_joints) {
            const idx n = static_cast<idx>(count.shape(0));
            need_shape(roots, std::array<idx, 4>{n, 2, 6, 8}, "feasible_intervals", "roots");
            need_shape(order, std::array<idx, 3>{n, 2, 48}, "feasible_intervals", "order");
            need_shape(starts, std::array<idx, 2>{n, 8}, "feasible_intervals", "starts");
            need_shape(ends, std::array<idx, 2>{n, 8}, "feasible_intervals", "ends");
            need_shape(count, std::array<idx, 2>{n, 8}, "feasible_intervals", "count");
            need_shape(points, std::array<idx, 3>{n, 8, 4}, "feasible_intervals", "points");
            need_shape(point_joints, std::array<idx, 4>{n, 8, 4, 2}, "feasible_intervals", "point_joints");
            IntervalInputs in{view(roots), view(order), view(starts), view(ends), view(count), view(points),
                              view(point_joints)};
            const auto o = in.order;
            for (idx i = 0; i < n; ++i)
                for (int g = 0; g < 2; ++g)
                    for (int k = 0; k < 48; ++k)
                        if (o(i, g, k) < 0 || o(i, g, k) >= 48)
                            throw std::invalid_argument("feasible_intervals: order entries must lie in [0, 48)");
            const std::int64_t kmax = bounds::intervals_width(in);
            for (idx i = 0; i < n; ++i) {
                for (int gc = 0; gc < 8; ++gc) {
                    // row_intervals' writes, counted: each must land in one of the K rows.
                    const std::int64_t sb = in.starts(i, gc), eb = in.ends(i, gc);
                    std::int64_t k = 0, top = 0;
                    int q = 0;
                    while (q < 4 && !std::isnan(in.points(i, gc, q))) ++q;
                    for (int p = 0; p < 64; ++p) {
                        if ((sb >> p) & 1) top = std::max(top, k + q + 1);
                        if ((eb >> p) & 1) top = std::max(top, ++k + q);
                    }
                    if (((sb | eb) >> 49) != 0 || sb < 0 || eb < 0 || std::max(top, k + q) > kmax)
                        throw std::invalid_argument(
                            "feasible_intervals: starts/ends must be masks of pieces 0..48 with at most "
                            "count intervals");
                }
            }
            View<double, 4> iv;
            View<std::int64_t, 4> bd;
            View<std::int64_t, 2> mg;
            auto a_iv = new_array<double, 4>({n, 8, kmax, 2}, &iv);
            auto a_bd = new_array<std::int64_t, 4>({n, 8, kmax, 2}, &bd);
            auto a_mg = new_array<std::int64_t, 2>({n, 8}, &mg);
            std::int64_t kept;
            {
                nb::gil_scoped_release release;
                kept = bounds::feasible_intervals(in, iv, bd, mg);
            }
            nb::object sl = nb::steal(PySlice_New(nullptr, nb::int_(kept).ptr(), nullptr));
            nb::object all = nb::steal(PySlice_New(nullptr, nullptr, nullptr));
            nb::tuple key = nb::make_tuple(all, all, sl);
            return nb::make_tuple(nb::cast(a_iv)[key], nb::cast(a_bd)[key], a_mg);
        },
        nb::arg("roots"), nb::arg("order"), nb::arg("starts"), nb::arg("ends"), nb::arg("count"), nb::arg("points"),
        nb::arg("point_joints"),
        "Intervals (n, 8, K, 2) [rad] (NaN-padded), their binding joints (n, 8, K, 2) int64 and "
        "their merged count (n, 8) from the FeasibleArrays fields roots (n, 2, 6, 8), order (n, 2, "
        "48) int8, starts, ends, count (n, 8) int64, points (n, 8, 4), point_joints (n, 8, 4, 2).");
    m.def(
        "bounds_constants",
        []() {
            nb::dict d;
            d["GAP_TOL"] = bounds::GAP_TOL;
            nb::list gs;
            for (const auto& row : bounds::GC_SIGNS) gs.append(nb::make_tuple(row[0], row[1], row[2]));
            d["GC_SIGNS"] = gs;
            nb::list pj;
            for (auto j : bounds::PSI_JOINTS) pj.append(j);
            d["PSI_JOINTS"] = pj;
            return d;
        },
        "The interval kernels' constants: GAP_TOL and the GC_SIGNS, PSI_JOINTS tables.");
}

void register_roots(nb::module_& m) {
    m.def(
        "trig_roots",
        [](NpIn<double, 1> a, NpIn<double, 1> b, NpIn<double, 1> k, double tangent_tol, NpIn<double, 1> scale) {
            const idx n = static_cast<idx>(a.shape(0));
            need_shape(b, std::array<idx, 1>{n}, "trig_roots", "b");
            need_shape(k, std::array<idx, 1>{n}, "trig_roots", "k");
            need_shape(scale, std::array<idx, 1>{n}, "trig_roots", "scale");
            View<double, 2> o;
            auto out = new_array<double, 2>({n, 2}, &o);
            const auto va = view(a), vb = view(b), vk = view(k), vs = view(scale);
            nb::gil_scoped_release release;
            for (idx i = 0; i < n; ++i) {
                const auto r = roots::trig_roots(va(i), vb(i), vk(i), tangent_tol, vs(i));
                o(i, 0) = r.first;
                o(i, 1) = r.second;
            }
            return out;
        },
        nb::arg("a"), nb::arg("b"), nb::arg("k"), nb::arg("tangent_tol"), nb::arg("scale"),
        "trig_roots row by row: both roots (n, 2) of a sin(psi) + b cos(psi) = k in [-pi, pi], NaN "
        "where none (a tangent root within tangent_tol (r + scale)).");
    m.def(
        "joint_roots",
        [](NpIn<double, 1> ea, NpIn<double, 1> eb, NpIn<double, 1> ec, double tangent_tol, NpIn<bool, 1> skip,
           NpIn<double, 1> scale, NpIn<double, 1> r, NpIn<double, 1> phi) {
            const idx n = static_cast<idx>(ea.shape(0));
            need_shape(eb, std::array<idx, 1>{n}, "joint_roots", "eb");
            need_shape(ec, std::array<idx, 1>{n}, "joint_roots", "ec");
            need_shape(skip, std::array<idx, 1>{n}, "joint_roots", "skip");
            need_shape(scale, std::array<idx, 1>{n}, "joint_roots", "scale");
            need_shape(r, std::array<idx, 1>{n}, "joint_roots", "r");
            need_shape(phi, std::array<idx, 1>{n}, "joint_roots", "phi");
            View<double, 2> o;
            auto out = new_array<double, 2>({n, 2}, &o);
            const auto va = view(ea), vb = view(eb), vc = view(ec), vs = view(scale), vr = view(r), vp = view(phi);
            const auto vk = view(skip);
            nb::gil_scoped_release release;
            for (idx i = 0; i < n; ++i) {
                const auto x = roots::joint_roots(va(i), vb(i), vc(i), tangent_tol, vk(i), vs(i), vr(i), vp(i));
                o(i, 0) = x.first;
                o(i, 1) = x.second;
            }
            return out;
        },
        nb::arg("ea"), nb::arg("eb"), nb::arg("ec"), nb::arg("tangent_tol"), nb::arg("skip"), nb::arg("scale"),
        nb::arg("r"), nb::arg("phi"),
        "joint_roots row by row (n, 2): roots of ea sin + eb cos + ec = 0, pi where none or skip.");
    m.def(
        "sort8",
        [](NpIn<double, 2> r) {
            need_shape(r, std::array<idx, 2>{-1, 8}, "sort8", "r");
            const idx n = static_cast<idx>(r.shape(0));
            View<double, 2> o;
            auto out = new_array<double, 2>({n, 8}, &o);
            const auto v = view(r);
            {
                nb::gil_scoped_release release;
                for (idx i = 0; i < n; ++i) {
                    for (int c = 0; c < 8; ++c) o(i, c) = v(i, c);  // (View::assign takes no const source)
                    roots::sort8(o[i]);
                }
            }
            return out;
        },
        nb::arg("r"), "Each row of r (n, 8) sorted by sort8 (a new array).");
    m.def(
        "merge_order",
        [](NpIn<double, 3> roots_g) {
            need_shape(roots_g, std::array<idx, 3>{-1, 6, 8}, "merge_order", "roots_g");
            const idx n = static_cast<idx>(roots_g.shape(0));
            View<std::int8_t, 2> o;
            View<std::int64_t, 1> nz, nr;
            auto order = new_array<std::int8_t, 2>({n, 48}, &o);
            auto a_nz = new_array<std::int64_t, 1>({n}, &nz);
            auto a_nr = new_array<std::int64_t, 1>({n}, &nr);
            const auto v = view(roots_g);
            {
                nb::gil_scoped_release release;
                Small<std::int64_t, 6> heads;
                for (idx i = 0; i < n; ++i) {
                    const roots::MergeOrder mo = roots::merge_order(v[i], heads.view(), o[i]);
                    nz(i) = mo.nz;
                    nr(i) = mo.n_real;
                }
            }
            return nb::make_tuple(order, a_nz, a_nr);
        },
        nb::arg("roots_g"),
        "merge_order per row of roots_g (n, 6, 8): (order (n, 48) int8, non-zero-width piece bits "
        "(n,) int64, count before the padding (n,) int64).");
    m.def(
        "touching",
        [](NpIn<bool, 4> ok, NpIn<double, 3> roots_g, NpIn<std::int64_t, 1> j, NpIn<std::int64_t, 1> k) {
            const idx n = static_cast<idx>(j.shape(0));
            need_shape(ok, std::array<idx, 4>{n, 2, 6, 9}, "touching", "ok_g");
            need_shape(roots_g, std::array<idx, 3>{n, 6, 8}, "touching", "roots_g");
            need_shape(k, std::array<idx, 1>{n}, "touching", "k");
            const auto vj = view(j), vk = view(k);
            for (idx i = 0; i < n; ++i)
                if (vj(i) < 0 || vj(i) > 5 || vk(i) < 0 || vk(i) > 6)
                    throw std::invalid_argument("touching: j must lie in [0, 5] and k in [0, 6]");
            View<bool, 1> o;
            auto out = new_array<bool, 1>({n}, &o);
            const auto vo = view(ok);
            const auto vr = view(roots_g);
            {
                nb::gil_scoped_release release;
                for (idx i = 0; i < n; ++i)
                    o(i) = roots::touching(vo[i], vr[i], static_cast<int>(vj(i)), static_cast<int>(vk(i)));
            }
            return out;
        },
        nb::arg("ok_g"), nb::arg("roots_g"), nb::arg("j"), nb::arg("k"),
        "touching row by row (n,) bool: ok_g (n, 2, 6, 9), roots_g (n, 6, 8), j, k (n,).");
}

void register_singular(nb::module_& m) {
    register_roots(m);
    register_bounds(m);
    m.def(
        "arm_plane",
        [](NpIn<double, 3> pose, NpIn<double, 2> dh0_inv, NpIn<double, 2> tool_inv, bool use_dh0, bool use_tool,
           NpIn<double, 1> geom, NpIn<double, 1> cos_alpha, NpIn<double, 1> sin_alpha, double orth_tol,
           double reach_tol) {
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, "arm_plane", "pose");
            const plane::PlaneArgs args = plane_args_of(dh0_inv, tool_inv, use_dh0, use_tool, geom, cos_alpha,
                                                        sin_alpha, orth_tol, reach_tol, "arm_plane");
            const idx n = static_cast<idx>(pose.shape(0));
            View<double, 2> x_sw, theta4;
            View<double, 1> dist;
            View<double, 5> shoulder, wrist, coef, split;
            View<double, 3> sing;
            View<std::int8_t, 3> deg;
            View<std::int8_t, 1> status;
            auto a_x = new_array<double, 2>({n, 3}, &x_sw);
            auto a_d = new_array<double, 1>({n}, &dist);
            auto a_t = new_array<double, 2>({n, 2}, &theta4);
            auto a_sh = new_array<double, 5>({n, 2, 3, 3, 3}, &shoulder);
            auto a_w = new_array<double, 5>({n, 2, 3, 3, 3}, &wrist);
            auto a_c = new_array<double, 5>({n, 2, 6, 2, 3}, &coef);
            auto a_sp = new_array<double, 5>({n, 2, 6, 2, 3}, &split);
            auto a_si = new_array<double, 3>({n, 2, 4}, &sing);
            auto a_de = new_array<std::int8_t, 3>({n, 2, 2}, &deg);
            auto a_st = new_array<std::int8_t, 1>({n}, &status);
            {
                nb::gil_scoped_release release;
                singular::arm_plane(view(pose), args, x_sw, dist, theta4, shoulder, wrist, coef, split, sing, deg,
                                    status);
            }
            return nb::make_tuple(a_x, a_d, a_t, a_sh, a_w, a_c, a_sp, a_si, a_de, a_st);
        },
        nb::arg("pose"), nb::arg("dh0_inv"), nb::arg("tool_inv"), nb::arg("use_dh0"), nb::arg("use_tool"),
        nb::arg("geom"), nb::arg("cos_alpha"), nb::arg("sin_alpha"), nb::arg("orth_tol"), nb::arg("reach_tol"),
        "The arm plane of poses (n, 4, 4), the arm's constants given as the fields of PlaneArgs: "
        "(x_sw, distance, theta4, shoulder, wrist, coefficients, split coefficients, singular points, "
        "degenerate sides int8, status int8); see armangle.arm_plane.arm_plane.");
    m.def(
        "arm_plane_bent",
        [](NpIn<double, 3> pose, NpIn<double, 1> bend, NpIn<double, 2> dh0_inv, NpIn<double, 2> tool_inv,
           bool use_dh0, bool use_tool, NpIn<double, 1> geom, NpIn<double, 1> cos_alpha, NpIn<double, 1> sin_alpha,
           double orth_tol, double reach_tol) {
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, "arm_plane_bent", "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            need_shape(bend, std::array<idx, 1>{n}, "arm_plane_bent", "bend");
            const plane::PlaneArgs args = plane_args_of(dh0_inv, tool_inv, use_dh0, use_tool, geom, cos_alpha,
                                                        sin_alpha, orth_tol, reach_tol, "arm_plane_bent");
            View<double, 2> x_sw, theta4;
            View<double, 1> dist;
            View<double, 5> shoulder, wrist, coef, split;
            View<double, 3> sing;
            View<std::int8_t, 3> deg;
            View<std::int8_t, 1> status, window;
            auto a_x = new_array<double, 2>({n, 3}, &x_sw);
            auto a_d = new_array<double, 1>({n}, &dist);
            auto a_t = new_array<double, 2>({n, 2}, &theta4);
            auto a_sh = new_array<double, 5>({n, 2, 3, 3, 3}, &shoulder);
            auto a_w = new_array<double, 5>({n, 2, 3, 3, 3}, &wrist);
            auto a_c = new_array<double, 5>({n, 2, 6, 2, 3}, &coef);
            auto a_sp = new_array<double, 5>({n, 2, 6, 2, 3}, &split);
            auto a_si = new_array<double, 3>({n, 2, 4}, &sing);
            auto a_de = new_array<std::int8_t, 3>({n, 2, 2}, &deg);
            auto a_st = new_array<std::int8_t, 1>({n}, &status);
            auto a_wi = new_array<std::int8_t, 1>({n}, &window);
            {
                nb::gil_scoped_release release;
                singular::arm_plane(view(pose), args, x_sw, dist, theta4, shoulder, wrist, coef, split, sing, deg,
                                    status, view(bend), window);
            }
            return nb::make_tuple(a_x, a_d, a_t, a_sh, a_w, a_c, a_sp, a_si, a_de, a_st, a_wi);
        },
        nb::arg("pose"), nb::arg("bend"), nb::arg("dh0_inv"), nb::arg("tool_inv"), nb::arg("use_dh0"),
        nb::arg("use_tool"), nb::arg("geom"), nb::arg("cos_alpha"), nb::arg("sin_alpha"), nb::arg("orth_tol"),
        nb::arg("reach_tol"),
        "arm_plane with a bend (n,) [rad] for the poses in a window (cpp/plane.hpp; NaN: bend 0), "
        "and an eleventh output: the window flag (n,) int8 (0 none, 1 stretched, 2 folded).");
    m.def(
        "midpoint_bounds",
        [](NpIn<double, 1> start, NpIn<double, 1> width, NpIn<double, 1> margin, bool plain, double tol) {
            need_shape(start, std::array<idx, 1>{6}, "midpoint_bounds", "start");
            need_shape(width, std::array<idx, 1>{6}, "midpoint_bounds", "width");
            need_shape(margin, std::array<idx, 1>{6}, "midpoint_bounds", "margin");
            View<double, 2> o;
            auto out = new_array<double, 2>({6, 4}, &o);
            {
                nb::gil_scoped_release release;
                singular::midpoint_bounds(view(start), view(width), view(margin), plain, tol, o);
            }
            return out;
        },
        nb::arg("start"), nb::arg("width"), nb::arg("margin"), nb::arg("plain"), nb::arg("tol"),
        "What the sweep's midpoint test compares with, (6, 4), from the psi joints' arcs (start, "
        "width (6,)), margins (6,), whether the arcs are plain and the test's slack tol [rad].");
    m.def("lowest_bit", &bounds::lowest_bit, nb::arg("low"), "The index of the lowest set bit of low.");
    m.def(
        "midpoint_flags",
        [](NpIn<double, 2> bounds, NpIn<bool, 1> cos_type, NpIn<double, 1> v_n, NpIn<double, 1> v_d,
           NpIn<double, 1> width, double tol) {
            const idx n = static_cast<idx>(v_n.shape(0));
            need_shape(bounds, std::array<idx, 2>{n, 4}, "midpoint_flags", "bounds");
            need_shape(cos_type, std::array<idx, 1>{n}, "midpoint_flags", "cos_type");
            need_shape(v_d, std::array<idx, 1>{n}, "midpoint_flags", "v_d");
            need_shape(width, std::array<idx, 1>{n}, "midpoint_flags", "width");
            View<bool, 2> o;
            auto out = new_array<bool, 2>({n, 2}, &o);
            const auto b = view(bounds);
            const auto ct = view(cos_type);
            const auto vn = view(v_n), vd = view(v_d), w = view(width);
            nb::gil_scoped_release release;
            for (idx i = 0; i < n; ++i) {
                const singular::Flags f = singular::midpoint_flags(b[i], ct(i), vn(i), vd(i), w(i), tol);
                o(i, 0) = f.plus;
                o(i, 1) = f.minus;
            }
            return out;
        },
        nb::arg("bounds"), nb::arg("cos_type"), nb::arg("v_n"), nb::arg("v_d"), nb::arg("width"), nb::arg("tol"),
        "midpoint_flags row by row: (n, 2) bool (+theta, -theta pass) for bounds (n, 4), cos_type, "
        "v_n, v_d, width (n,).");
    m.def(
        "arc_tests",
        [](NpIn<double, 1> theta, NpIn<double, 1> start, NpIn<double, 1> width, NpIn<double, 1> margin, bool plain,
           double tol) {
            const idx n = static_cast<idx>(theta.shape(0));
            need_shape(start, std::array<idx, 1>{n}, "arc_tests", "start");
            need_shape(width, std::array<idx, 1>{n}, "arc_tests", "width");
            need_shape(margin, std::array<idx, 1>{n}, "arc_tests", "margin");
            View<double, 2> o;
            auto out = new_array<double, 2>({n, 4}, &o);
            const auto t = view(theta), s = view(start), w = view(width), mg = view(margin);
            nb::gil_scoped_release release;
            for (idx i = 0; i < n; ++i) {
                o(i, 0) = singular::in_arc(t(i), s(i), w(i), tol);
                o(i, 1) = singular::in_limits(t(i), s(i), w(i), plain, tol);
                o(i, 2) = singular::off_singular(t(i), mg(i), tol);
                o(i, 3) = singular::circle_distance(t(i), s(i));
            }
            return out;
        },
        nb::arg("theta"), nb::arg("start"), nb::arg("width"), nb::arg("margin"), nb::arg("plain"), nb::arg("tol"),
        "Row by row (n, 4): in_arc(theta, start, width, tol), in_limits(..., plain, tol), "
        "off_singular(theta, margin, tol) (as 0/1) and circle_distance(theta, start).");
    m.def(
        "point_ok",
        [](NpIn<double, 4> coef, NpIn<double, 4> split, NpIn<double, 2> sing, NpIn<std::int8_t, 2> deg,
           NpIn<std::int64_t, 1> g2, NpIn<std::int64_t, 1> g6, NpIn<double, 1> psi, NpIn<double, 1> start,
           NpIn<double, 1> width, NpIn<double, 1> margin, NpIn<double, 2> split_start, NpIn<double, 2> split_width,
           double tol) {
            const idx n = static_cast<idx>(psi.shape(0));
            need_shape(coef, std::array<idx, 4>{n, 6, 2, 3}, "point_ok", "coef");
            need_shape(split, std::array<idx, 4>{n, 6, 2, 3}, "point_ok", "split");
            need_shape(sing, std::array<idx, 2>{n, 4}, "point_ok", "singular");
            need_shape(deg, std::array<idx, 2>{n, 2}, "point_ok", "degenerate");
            need_shape(g2, std::array<idx, 1>{n}, "point_ok", "g2");
            need_shape(g6, std::array<idx, 1>{n}, "point_ok", "g6");
            need_shape(start, std::array<idx, 1>{6}, "point_ok", "start");
            need_shape(width, std::array<idx, 1>{6}, "point_ok", "width");
            need_shape(margin, std::array<idx, 1>{6}, "point_ok", "margin");
            need_shape(split_start, std::array<idx, 2>{2, 2}, "point_ok", "split_start");
            need_shape(split_width, std::array<idx, 2>{2, 2}, "point_ok", "split_width");
            PointLimits lim{view(start), view(width), view(margin), view(split_start), view(split_width)};
            View<bool, 1> o;
            auto out = new_array<bool, 1>({n}, &o);
            const auto c = view(coef), sp = view(split);
            const auto si = view(sing);
            const auto de = view(deg);
            const auto a2 = view(g2), a6 = view(g6);
            const auto ps = view(psi);
            nb::gil_scoped_release release;
            for (idx i = 0; i < n; ++i)
                o(i) = singular::point_ok(c[i], sp[i], si[i], de[i], a2(i), a6(i), ps(i), lim, tol);
            return out;
        },
        nb::arg("coef"), nb::arg("split"), nb::arg("singular"), nb::arg("degenerate"), nb::arg("g2"), nb::arg("g6"),
        nb::arg("psi"), nb::arg("start"), nb::arg("width"), nb::arg("margin"), nb::arg("split_start"),
        nb::arg("split_width"), nb::arg("tol"),
        "point_ok row by row (n,) bool: one GC4's coef, split (n, 6, 2, 3), singular (n, 4), "
        "degenerate (n, 2) int8, GC signs g2, g6 (n,), psi (n,), and the limits' arcs.");
    m.def(
        "isolated_points",
        [](NpIn<double, 4> coef, NpIn<double, 4> split, NpIn<double, 2> sing, NpIn<std::int8_t, 2> deg,
           NpIn<std::int64_t, 1> g2, NpIn<std::int64_t, 1> g6, NpIn<double, 3> roots_g, NpIn<std::int8_t, 2> order,
           NpIn<std::int64_t, 1> tot, NpIn<double, 1> start, NpIn<double, 1> width, NpIn<double, 1> margin,
           NpIn<double, 2> split_start, NpIn<double, 2> split_width) {
            const idx n = static_cast<idx>(tot.shape(0));
            need_shape(coef, std::array<idx, 4>{n, 6, 2, 3}, "isolated_points", "coef");
            need_shape(split, std::array<idx, 4>{n, 6, 2, 3}, "isolated_points", "split");
            need_shape(sing, std::array<idx, 2>{n, 4}, "isolated_points", "singular");
            need_shape(deg, std::array<idx, 2>{n, 2}, "isolated_points", "degenerate");
            need_shape(g2, std::array<idx, 1>{n}, "isolated_points", "g2");
            need_shape(g6, std::array<idx, 1>{n}, "isolated_points", "g6");
            need_shape(roots_g, std::array<idx, 3>{n, 6, 8}, "isolated_points", "roots_g");
            need_shape(order, std::array<idx, 2>{n, 48}, "isolated_points", "order");
            need_shape(start, std::array<idx, 1>{6}, "isolated_points", "start");
            need_shape(width, std::array<idx, 1>{6}, "isolated_points", "width");
            need_shape(margin, std::array<idx, 1>{6}, "isolated_points", "margin");
            need_shape(split_start, std::array<idx, 2>{2, 2}, "isolated_points", "split_start");
            need_shape(split_width, std::array<idx, 2>{2, 2}, "isolated_points", "split_width");
            const auto vo = view(order);
            for (idx i = 0; i < n; ++i)
                for (int k = 0; k < 48; ++k)
                    if (vo(i, k) < 0 || vo(i, k) >= 48)
                        throw std::invalid_argument("isolated_points: order entries must lie in [0, 48)");
            PointLimits lim{view(start), view(width), view(margin), view(split_start), view(split_width)};
            static const std::int64_t psi_joints[6] = {0, 1, 2, 4, 5, 6};
            const View<const std::int64_t, 1> pj(psi_joints, std::array<idx, 1>{6});
            View<std::int64_t, 1> fo;
            View<double, 2> po;
            View<std::int64_t, 3> jo;
            auto a_f = new_array<std::int64_t, 1>({n}, &fo);
            auto a_p = new_array<double, 2>({n, 4}, &po);
            auto a_j = new_array<std::int64_t, 3>({n, 4, 2}, &jo);
            const auto c = view(coef), sp = view(split);
            const auto si = view(sing);
            const auto de = view(deg);
            const auto a2 = view(g2), a6 = view(g6), tt = view(tot);
            const auto rg = view(roots_g);
            {
                nb::gil_scoped_release release;
                for (idx i = 0; i < n; ++i) {
                    po[i].fill(NAN);
                    fo(i) = singular::isolated_points(c[i], sp[i], si[i], de[i], a2(i), a6(i), rg[i], vo[i], tt(i),
                                                      lim, pj, po[i], jo[i]);
                }
            }
            return nb::make_tuple(a_f, a_p, a_j);
        },
        nb::arg("coef"), nb::arg("split"), nb::arg("singular"), nb::arg("degenerate"), nb::arg("g2"), nb::arg("g6"),
        nb::arg("roots_g"), nb::arg("order"), nb::arg("tot"), nb::arg("start"), nb::arg("width"), nb::arg("margin"),
        nb::arg("split_start"), nb::arg("split_width"),
        "isolated_points row by row: (count (n,), points (n, 4) NaN-padded, joints (n, 4, 2)) for one "
        "GC4's coef, split (n, 6, 2, 3), singular (n, 4), degenerate (n, 2), GC signs g2, g6 (n,), "
        "boundaries roots_g (n, 6, 8), their order (n, 48) int8, piece mask tot (n,) and the limits' arcs.");
    m.def(
        "singular_constants",
        []() {
            nb::dict d;
            d["SINGULAR_TOL"] = singular::SINGULAR_TOL;
            d["DEGENERATE_TOL"] = singular::DEGENERATE_TOL;
            d["SNAP_TOL"] = singular::SNAP_TOL;
            d["LIMIT_TOL"] = singular::LIMIT_TOL;
            d["RUN_TOL"] = singular::RUN_TOL;
            d["FLAT"] = singular::FLAT;
            nb::list ct;
            for (bool b : singular::COS_TYPE) ct.append(b);
            d["COS_TYPE"] = ct;
            return d;
        },
        "The singular-set kernels' constants by name (Python: armangle.kernels.singular).");
}

}  // namespace armangle
