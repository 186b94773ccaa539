// Bindings of the plane kernels (cpp/plane.hpp) and the joint rates (cpp/rates.hpp) into
// armangle._core: pose_defects, dh_frames, fk, joint_rates and the plane's constants.
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "bind.hpp"
#include "bind_args.hpp"
#include "plane.hpp"
#include "rates.hpp"

namespace armangle {

void register_plane(nb::module_& m) {
    m.def("wrap_mod", &wrap_mod, nb::arg("x"), nb::arg("m"),
          "x mod m (m > 0) with numpy's sign convention, in [0, m] (cpp/common.hpp).");
    m.def(
        "pose_defects",
        [](NpIn<double, 3> pose, double tol) {
            need_shape(pose, std::array<idx, 3>{-1, 4, 4}, "pose_defects", "pose");
            const idx n = static_cast<idx>(pose.shape(0));
            View<std::int8_t, 1> st;
            View<double, 1> dev;
            auto status = new_array<std::int8_t, 1>({n}, &st);
            auto deviation = new_array<double, 1>({n}, &dev);
            {
                nb::gil_scoped_release release;
                plane::pose_defects(view(pose), tol, st, dev);
            }
            return nb::make_tuple(status, deviation);
        },
        nb::arg("pose"), nb::arg("tol"),
        "Per-pose (status int8 (n,), max |R^T R - I| (n,)) of poses (n, 4, 4): IKStatus OK, "
        "NONFINITE, INVALID_ROTATION or INVALID_LAST_ROW to tol (see validation.pose_defects).");
    m.def(
        "dh_frames",
        [](NpIn<double, 2> theta, NpIn<double, 1> d, NpIn<double, 1> ca, NpIn<double, 1> sa) {
            need_shape(theta, std::array<idx, 2>{-1, 7}, "dh_frames", "theta");
            need_shape(d, std::array<idx, 1>{7}, "dh_frames", "d");
            need_shape(ca, std::array<idx, 1>{7}, "dh_frames", "ca");
            need_shape(sa, std::array<idx, 1>{7}, "dh_frames", "sa");
            const idx n = static_cast<idx>(theta.shape(0));
            View<double, 4> o;
            auto out = new_array<double, 4>({n, 8, 4, 4}, &o);
            {
                nb::gil_scoped_release release;
                plane::dh_frames(view(theta), view(d), view(ca), view(sa), o);
            }
            return out;
        },
        nb::arg("theta"), nb::arg("d"), nb::arg("ca"), nb::arg("sa"),
        "Poses (n, 8, 4, 4) of DH frames 0..7 in DH frame 0 for DH angles theta (n, 7), DH "
        "offsets d (7,) and the twists' cosines ca and sines sa (7,).");
    m.def(
        "fk",
        [](NpIn<double, 2> theta, NpIn<double, 1> d, NpIn<double, 1> ca, NpIn<double, 1> sa, NpIn<double, 2> dh0,
           NpIn<double, 2> tool, bool use_dh0, bool use_tool) {
            need_shape(theta, std::array<idx, 2>{-1, 7}, "fk", "theta");
            need_shape(d, std::array<idx, 1>{7}, "fk", "d");
            need_shape(ca, std::array<idx, 1>{7}, "fk", "ca");
            need_shape(sa, std::array<idx, 1>{7}, "fk", "sa");
            need_shape(dh0, std::array<idx, 2>{4, 4}, "fk", "dh0");
            need_shape(tool, std::array<idx, 2>{4, 4}, "fk", "tool");
            const idx n = static_cast<idx>(theta.shape(0));
            View<double, 3> o;
            auto out = new_array<double, 3>({n, 4, 4}, &o);
            {
                nb::gil_scoped_release release;
                plane::fk(view(theta), view(d), view(ca), view(sa), view(dh0), view(tool),
                          use_dh0, use_tool, o);
            }
            return out;
        },
        nb::arg("theta"), nb::arg("d"), nb::arg("ca"), nb::arg("sa"), nb::arg("dh0"), nb::arg("tool"),
        nb::arg("use_dh0"), nb::arg("use_tool"),
        "Tool poses dh0 @ T_07(theta) @ tool (n, 4, 4) for DH angles theta (n, 7) (either factor "
        "skipped where its flag is False).");
    m.def(
        "joint_rates",
        [](NpIn<double, 5> coef, NpIn<double, 1> psi, NpIn<std::int64_t, 1> pose, NpIn<std::int64_t, 1> gc4,
           NpOut<double, 1> out) {
            need_shape(coef, std::array<idx, 5>{-1, 2, 6, 2, 3}, "joint_rates", "coef");
            const idx n = static_cast<idx>(psi.shape(0));
            need_shape(pose, std::array<idx, 1>{n}, "joint_rates", "pose");
            need_shape(gc4, std::array<idx, 1>{n}, "joint_rates", "gc4");
            need_shape(out, std::array<idx, 1>{n}, "joint_rates", "out");
            const auto pv = view(pose), gv = view(gc4);
            const idx np_ = static_cast<idx>(coef.shape(0));
            for (idx k = 0; k < n; ++k) {
                if (pv(k) < 0 || pv(k) >= np_)
                    throw std::invalid_argument("joint_rates: pose indices must lie in [0, " +
                                                std::to_string(np_) + ")");
                if (gv(k) < 0 || gv(k) > 1) throw std::invalid_argument("joint_rates: gc4 must be 0 or 1");
            }
            nb::gil_scoped_release release;
            rates::joint_rates(view(coef), view(psi), pv, gv, view(out));
        },
        nb::arg("coef"), nb::arg("psi"), nb::arg("pose"), nb::arg("gc4"), nb::arg("out").noconvert(),
        "out[k] = the largest |d theta / d psi| over the psi joints at psi[k] (n,) for plane "
        "coefficients coef (poses, 2, 6, 2, 3), pose index pose[k] and elbow index gc4[k] (int64); "
        "nan at an exact singular point (0 / 0).");
    m.def(
        "plane_constants",
        []() {
            nb::dict d;
            d["STRETCH_TOL"] = plane::STRETCH_TOL;
            d["FOLD_TOL"] = plane::FOLD_TOL;
            d["WINDOW_BIT"] = plane::WINDOW_BIT;
            d["OK"] = plane::OK;
            d["UNREACHABLE"] = plane::UNREACHABLE;
            d["NONFINITE"] = plane::NONFINITE;
            d["INVALID_ROTATION"] = plane::INVALID_ROTATION;
            d["INVALID_LAST_ROW"] = plane::INVALID_LAST_ROW;
            return d;
        },
        "The plane kernels' constants (tolerances and IKStatus codes) by name.");
}

}  // namespace armangle
