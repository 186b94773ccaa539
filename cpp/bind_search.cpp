// Bindings of the Chebyshev disturbance search (cheb_resolve.hpp, cheb_select.hpp) and of
// the path planner's relaxation (relax.hpp) into armangle._core.
#include <nanobind/nanobind.h>
#include <nanobind/stl/tuple.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind.hpp"
#include "ccall.hpp"
#include "cheb_resolve.hpp"
#include "cheb_select.hpp"
#include "relax.hpp"

namespace armangle {

namespace {

template <class A>
void need(const A& a, std::initializer_list<idx> ext, const char* fn, const char* name) {
    bool ok = a.ndim() == ext.size();
    std::size_t k = 0;
    for (idx e : ext) {
        if (ok && e >= 0 && static_cast<idx>(a.shape(k)) != e) ok = false;
        ++k;
    }
    if (ok) return;
    std::string want = "(", got = "(";
    k = 0;
    for (idx e : ext) {
        want += (e >= 0 ? std::to_string(e) : std::string("n")) + (k + 1 < ext.size() ? ", " : "");
        ++k;
    }
    for (std::size_t j = 0; j < a.ndim(); ++j) got += std::to_string(a.shape(j)) + (j + 1 < a.ndim() ? ", " : "");
    if (ext.size() == 1) want += ",";
    if (a.ndim() == 1) got += ",";
    throw std::invalid_argument(std::string(fn) + ": " + name + " must have shape " + want + "), got " + got + ")");
}

// A C-contiguous copy of a 1-D or 2-D view.
template <class T>
std::vector<T> contiguous(const View<const T, 1>& v) {
    std::vector<T> out(static_cast<std::size_t>(v.size()));
    for (idx i = 0; i < v.shape[0]; ++i) out[i] = v(i);
    return out;
}
template <class T>
std::vector<T> contiguous(const View<const T, 2>& v) {
    std::vector<T> out(static_cast<std::size_t>(v.size()));
    for (idx i = 0; i < v.shape[0]; ++i)
        for (idx j = 0; j < v.shape[1]; ++j) out[i * v.shape[1] + j] = v(i, j);
    return out;
}

// The generated objective fn and its work function, where it takes the search's 7 inputs and
// has exactly its n_out outputs (no scratch entries: the calls share one output array).
ccall::casadi_fn usable(int n_steps, bool derivative, ccall::casadi_work_fn* work) {
    ccall::casadi_fn f = ccall::objective_of(n_steps, derivative, work);
    if (!f) return nullptr;
    long long sz[4] = {0, 0, 0, 0};
    if ((*work)(&sz[0], &sz[1], &sz[2], &sz[3]) != 0 || sz[1] != 1 + (derivative ? 1 : 0) || sz[0] < 7)
        return nullptr;
    return f;
}

// Status codes of chebyshev_search (0: a result).
enum : int {
    FOUND = 0,
    PIECES_OVERFLOW = 1,  // resolve_pieces' or select_candidates' arrays too small
    NOT_FINITE = 2,       // a value not finite
    NO_PIECES = 3,        // no piece (or more than search_pieces' arrays hold)
    MODEL_BROKEN = 4,     // the model's deviation at the candidates above rtol
    BAD_RESOLUTION = 5,   // a resolution not finite and positive
    NOT_COMPILED = 6,     // a variant of the objective not compiled in
    NO_CANDIDATE = 7,     // (never expected) pieces but no candidate
};

}  // namespace

void register_search(nb::module_& m) {
    m.def(
        "chebyshev_search",
        [](NpIn<double, 2> iv, NpIn<std::int64_t, 1> col, NpIn<double, 2> excl, NpIn<double, 2> sing,
           NpIn<double, 4> pcoef, NpIn<double, 2> coef, NpIn<double, 2> cos26, NpIn<double, 1> theta4,
           NpIn<double, 1> start, NpIn<double, 1> params, double resolution, double joint_res, double tol,
           double rtol, double xtol, double gap, int n_steps, NpIn<double, 1> nodes, NpIn<double, 3> cmap,
           NpIn<double, 3> vander, NpIn<double, 2> markov, NpIn<double, 3> curvm, NpIn<double, 2> dense_t,
           idx max_pieces, idx max_candidates, NpIn<double, 2> arm_offsets, NpIn<double, 4> joint_coef) {
            const char* fn = "chebyshev_search";
            need(iv, {-1, 2}, fn, "intervals");
            need(col, {static_cast<idx>(iv.shape(0))}, fn, "columns");
            need(excl, {8, -1}, fn, "excluded");
            need(sing, {2, 4}, fn, "singular");
            need(pcoef, {2, 6, 2, 3}, fn, "plane_coefficients");
            need(coef, {8, 36}, fn, "coef");
            need(cos26, {8, 2}, fn, "cos26");
            need(theta4, {8}, fn, "theta4");
            need(start, {7}, fn, "q_start");
            const bool plain = arm_offsets.shape(0) == 0;
            if (!plain) {
                need(arm_offsets, {4, 7}, fn, "arm_offsets");
                need(joint_coef, {8, 6, 2, 3}, fn, "joint_coef");
            }
            const idx deg_max = cheb_resolve::MAX_DEGREE, w = deg_max + 1;
            need(nodes, {w}, fn, "nodes");  // 17 points, then 16 and 32 new ones
            need(cmap, {cheb_resolve::LEVELS, w, w}, fn, "cmap");
            need(vander, {cheb_resolve::LEVELS, w, 4 * deg_max + 1}, fn, "vander");
            need(markov, {cheb_resolve::LEVELS, w}, fn, "markov");
            need(curvm, {cheb_resolve::LEVELS, w, 4 * deg_max + 1}, fn, "curvm");
            need(dense_t, {cheb_resolve::LEVELS, 4 * deg_max + 1}, fn, "dense_t");
            for (std::size_t i = 0; i < col.shape(0); ++i) {
                const std::int64_t k = col.data()[i * col.stride(0)];
                if (k < 0 || k >= 8) throw std::invalid_argument("chebyshev_search: columns must be in 0..7");
            }
            // The tables' rows are read as contiguous runs (cheb_resolve::matvec).
            for (const auto* t : {&cmap, &vander, &curvm})
                if (t->stride(2) != 1) throw std::invalid_argument("chebyshev_search: the tables' rows must be contiguous");
            const idx nk = static_cast<idx>(iv.shape(0)), ew = static_cast<idx>(excl.shape(1));
            // The task's columns and shared inputs, copied contiguous (the C functions read rows).
            const std::vector<double> c_coef = contiguous(view(coef)), c_cos = contiguous(view(cos26));
            const std::vector<double> c_th = contiguous(view(theta4)), c_start = contiguous(view(start));
            const std::vector<double> c_par = contiguous(view(params)), offsets(7, 0.0);
            const View<const double, 4> pc = view(pcoef);
            // The plane of one pose, as joint_rates takes it: (1, 2, 6, 2, 3).
            const idx rext[5] = {1, 2, 6, 2, 3};
            const idx rstr[5] = {0, pc.stride[0], pc.stride[1], pc.stride[2], pc.stride[3]};
            const View<const double, 5> rcoef(pc.data, rext, rstr);
            int status = FOUND;
            std::int64_t counts[2] = {0, 0}, tally[3] = {0, 0, 0};
            cheb_resolve::Pieces d;
            cheb_select::Candidates cand;
            cheb_select::Info info;
            {
                nb::gil_scoped_release release;
                ccall::casadi_work_fn wk[3];
                const ccall::casadi_fn fns[3] = {usable(2, false, &wk[0]), usable(6, true, &wk[1]),
                                                 usable(n_steps, false, &wk[2])};
                if (!(std::isfinite(resolution) && resolution > 0 && std::isfinite(joint_res) && joint_res > 0)) {
                    status = BAD_RESOLUTION;
                } else if (!fns[0] || !fns[1] || !fns[2]) {
                    status = NOT_COMPILED;
                } else {
                    const idx cap = 4 * (nk * (5 + 2 * ew) + 1);  // at most 5 + 2 E parts per interval, 4 ways each
                    Buf<double, 1> p_lo({cap}), p_hi({cap});
                    Buf<std::int64_t, 1> p_g({cap});
                    const idx np_ = cheb_resolve::search_pieces(view(iv), view(col), view(excl),
                                                                view(sing), pc, gap, p_lo.v, p_hi.v, p_g.v);
                    std::vector<double> w_lo, w_hi, z_lo;
                    std::vector<std::int64_t> w_g, z_g;
                    for (idx i = 0; i < np_; ++i) {
                        if (p_hi.v(i) - p_lo.v(i) > 0) {
                            w_lo.push_back(p_lo.v(i));
                            w_hi.push_back(p_hi.v(i));
                            w_g.push_back(p_g.v(i));
                        } else {
                            z_lo.push_back(p_lo.v(i));
                            z_g.push_back(p_g.v(i));
                        }
                    }
                    if (np_ <= 0) {
                        status = NO_PIECES;
                    } else {
                        ccall::Caller cl({wk[0], wk[1], wk[2]}, offsets.data(), c_start.data(), c_par.data());
                        const idx e8[2] = {8, 36}, s8[2] = {36, 1}, e2[2] = {8, 2}, s2[2] = {2, 1}, e1[1] = {8},
                                  s1[1] = {1};
                        cl.coef = View<const double, 2>(c_coef.data(), e8, s8);
                        cl.cos26 = View<const double, 2>(c_cos.data(), e2, s2);
                        cl.theta4 = View<const double, 1>(c_th.data(), e1, s1);
                        if (!plain) {
                            const View<const double, 2> ao = view(arm_offsets);
                            ccall::Offsets& o = cl.offsets;
                            o.plain = false;
                            o.coef = view(joint_coef);
                            for (int i = 0; i < 7; ++i) {
                                o.sign[i] = ao(0, i);
                                o.offset[i] = ao(1, i);
                                o.lower[i] = ao(2, i);
                                o.upper[i] = ao(3, i);
                            }
                        }
                        status = cheb_resolve::resolve_pieces(fns[0], cl, rcoef, w_lo.data(), w_hi.data(),
                                                              w_g.data(), static_cast<idx>(w_lo.size()), tol,
                                                              resolution, joint_res, view(nodes), view(cmap),
                                                              max_pieces, d, counts);
                        if (status == FOUND)
                            status = cheb_select::select_candidates(
                                fns, cl, d, z_lo.data(), z_g.data(), static_cast<idx>(z_lo.size()), rtol, xtol,
                                view(vander), view(markov), view(curvm), view(dense_t), max_candidates,
                                cand, info, tally);
                        if (status == FOUND && info.candidates == 0) status = NO_CANDIDATE;
                        if (status == FOUND && info.deviation > rtol) status = MODEL_BROKEN;
                    }
                }
            }
            // Every column evaluated, as the numpy search counts them (derivative ones too);
            // the result's evaluations are the model's and the full objective's.
            const std::int64_t used = counts[1] + tally[0] + tally[1] + tally[2];
            const std::int64_t evaluations = counts[1] + tally[0] + tally[1];
            const idx nc = status == FOUND ? info.candidates : 0;
            View<double, 1> vx, vv;
            View<std::int64_t, 1> vg;
            auto ax = new_array<double, 1>({nc}, &vx);
            auto ag = new_array<std::int64_t, 1>({nc}, &vg);
            auto av = new_array<double, 1>({nc}, &vv);
            for (idx k = 0; k < nc; ++k) {
                vx(k) = cand.x[k];
                vg(k) = cand.g[k];
                vv(k) = cand.v[k];
            }
            const idx b = info.best;
            const bool ok = status == FOUND;
            return nb::make_tuple(status, used, ok ? cand.x[b] : NAN, ok ? cand.g[b] : -1, ok ? cand.v[b] : NAN,
                                  info.piece_lo, info.piece_hi, info.degree, info.error, info.pieces, evaluations,
                                  info.unresolved, ax, ag, av, info.excluded, info.deviation);
        },
        nb::arg("intervals"), nb::arg("columns"), nb::arg("excluded"), nb::arg("singular"),
        nb::arg("plane_coefficients"), nb::arg("coef"), nb::arg("cos26"), nb::arg("theta4"), nb::arg("q_start"),
        nb::arg("params"), nb::arg("resolution"), nb::arg("joint_resolution"), nb::arg("tol"), nb::arg("rtol"),
        nb::arg("xtol"), nb::arg("gap"), nb::arg("n_steps"), nb::arg("nodes"), nb::arg("cmap"), nb::arg("vander"),
        nb::arg("markov"), nb::arg("curvm"), nb::arg("dense_t"), nb::arg("max_pieces"), nb::arg("max_candidates"),
        nb::arg("arm_offsets"), nb::arg("joint_coef"),
        "The Chebyshev search of one task's |delta_q|^2 (armangle.compiled_search): (status, columns "
        "evaluated, arm angle, column, value, piece lo, piece hi, degree, error, pieces, evaluations, "
        "unresolved, candidates' x, column, value, excluded, model deviation); status 0: found, else "
        "the search does not apply (1 arrays too small, 2 a value not finite, 3 no piece, 4 the model "
        "broke its bound, 5 a bad resolution, 6 an objective not compiled in). arm_offsets: (0, 7) for "
        "an arm whose joints are its DH angles, else (4, 7): joint signs, offsets, lower and upper "
        "limits, and joint_coef the columns' (8, 6, 2, 3) joint coefficients (the joint offsets of "
        "each column computed from them).");
    m.def(
        "relax",
        [](NpIn<double, 2> q_from, NpIn<double, 1> c_from, NpIn<std::int64_t, 1> order, NpIn<double, 1> keys,
           idx key, NpIn<double, 2> q_to, NpIn<double, 1> node_to, NpIn<double, 1> step, double length_weight) {
            const char* fn = "relax";
            need(q_from, {-1, 7}, fn, "q_from");
            const idx n = static_cast<idx>(q_from.shape(0)), nt = static_cast<idx>(q_to.shape(0));
            need(c_from, {n}, fn, "c_from");
            need(order, {n}, fn, "order");
            need(keys, {n}, fn, "keys");
            need(q_to, {-1, 7}, fn, "q_to");
            need(node_to, {nt}, fn, "node_to");
            need(step, {7}, fn, "step");
            if (key < 0 || key >= 7) throw std::invalid_argument("relax: key must be a joint index 0..6");
            const View<const std::int64_t, 1> ov = view(order);
            for (idx t = 0; t < n; ++t)
                if (ov(t) < 0 || ov(t) >= n) throw std::invalid_argument("relax: order must index the sources");
            View<double, 1> best;
            View<std::int64_t, 1> back;
            auto a_best = new_array<double, 1>({nt}, &best);
            auto a_back = new_array<std::int64_t, 1>({nt}, &back);
            {
                nb::gil_scoped_release release;
                relax::relax(view(q_from), view(c_from), ov, view(keys), key, view(q_to),
                             view(node_to), view(step), length_weight, best, back);
            }
            return nb::make_tuple(a_best, a_back);
        },
        nb::arg("q_from"), nb::arg("c_from"), nb::arg("order"), nb::arg("keys"), nb::arg("key"), nb::arg("q_to"),
        nb::arg("node_to"), nb::arg("step"), nb::arg("length_weight"),
        "(best, back) of one step of the path planner's programme: best[j] the least c_from[i] + "
        "length_weight |q_to[j] - q_from[i]| + node_to[j] over the sources i within step of target j "
        "(every joint), back[j] that source (-1 and inf: none); order sorts the sources by joint key, "
        "keys their sorted values.");
    m.def(
        "search_constants",
        []() {
            return nb::make_tuple(cheb_resolve::LEVELS, cheb_resolve::START_DEGREE, cheb_resolve::MAX_DEPTH,
                                  cheb_resolve::MAX_DEGREE, cheb_select::SECANT_STEPS, cheb_select::MAX_ITER);
        },
        "(LEVELS, START_DEGREE, MAX_DEPTH, MAX_DEGREE, SECANT_STEPS, MAX_ITER) of the native search.");
}

}  // namespace armangle
