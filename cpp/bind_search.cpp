// Bindings of the Chebyshev disturbance search (cheb_resolve.hpp, cheb_select.hpp) and of
// the path planner's relaxation (relax.hpp) into armangle._core.
#include <nanobind/nanobind.h>
#include <nanobind/stl/tuple.h>

#include <array>
#include <exception>
#include <memory>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind.hpp"
#include "ccall.hpp"
#include "cheb_resolve.hpp"
#include "cheb_select.hpp"
#include "search_eval.hpp"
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
    NOT_FINITE = search_eval::NOT_FINITE,  // a model or objective value not finite
    NO_PIECES = 3,                         // no piece
    MODEL_BROKEN = 4,                      // the model's deviation at the candidates above rtol
    BAD_RESOLUTION = 5,                    // a resolution not finite and positive
    NOT_COMPILED = 6,                      // a kind served by the generated C that is not compiled in
};

// Values from Python callables (psi (n,), column (n,)) -> (n,) float64 for the kinds that have
// one, else from the generated C. The GIL is taken only around each call; an exception of
// the callable stops the search and is rethrown by the binding.
struct Mixed final : search_eval::Evaluator {
    search_eval::CEval c;
    nb::object py[3];
    bool is_py[3] = {false, false, false};
    std::exception_ptr error;
    int raw(int kind, const double* x, const std::int64_t* g, idx n, double* out) override {
        if (!is_py[kind]) {
            c.run(kind, x, g, n, out);
            return search_eval::OK;
        }
        nb::gil_scoped_acquire acquire;
        try {
            View<double, 1> vx;
            View<std::int64_t, 1> vg;
            auto ax = new_array<double, 1>({n}, &vx);
            auto ag = new_array<std::int64_t, 1>({n}, &vg);
            for (idx i = 0; i < n; ++i) {
                vx(i) = x[i];
                vg(i) = g[i];
            }
            nb::object r = py[kind](ax, ag);
            auto arr = nb::cast<nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>>(r);
            if (static_cast<idx>(arr.shape(0)) != n)
                throw std::invalid_argument("chebyshev_search: a callable returned " + std::to_string(arr.shape(0)) +
                                            " values for " + std::to_string(n) + " columns");
            for (idx i = 0; i < n; ++i) out[i] = arr.data()[i * arr.stride(0)];
        } catch (...) {
            error = std::current_exception();
            return search_eval::FAILED;
        }
        return search_eval::OK;
    }
};

// The inputs of one search besides its values: the pieces (from feasible sets or given with
// their cuts), the plane for the spacing test, the tables.
struct Setup {
    std::vector<double> w_lo, w_hi, z_lo;  // pieces of positive width; points
    std::vector<std::int64_t> w_g, z_g;
    bool spacing = false;
    View<const double, 5> rcoef;
};

// The generated C's inputs (coef, cos26, theta4, q_start, params, arm_offsets, joint_coef),
// copied contiguous, and the Caller over them.
struct Generated {
    std::vector<double> coef, cos, th, start, par, zeros = std::vector<double>(7, 0.0);
    std::unique_ptr<ccall::Caller> cl;
};

void check_tables(const NpIn<double, 1>& nodes, const NpIn<double, 3>& cmap, const NpIn<double, 3>& vander,
                  const NpIn<double, 2>& markov, const NpIn<double, 3>& curvm, const NpIn<double, 2>& dense_t) {
    const char* fn = "chebyshev_search";
    const idx deg_max = cheb_resolve::MAX_DEGREE, w = deg_max + 1;
    need(nodes, {w}, fn, "nodes");  // 17 points, then 16 and 32 new ones
    need(cmap, {cheb_resolve::LEVELS, w, w}, fn, "cmap");
    need(vander, {cheb_resolve::LEVELS, w, 4 * deg_max + 1}, fn, "vander");
    need(markov, {cheb_resolve::LEVELS, w}, fn, "markov");
    need(curvm, {cheb_resolve::LEVELS, w, 4 * deg_max + 1}, fn, "curvm");
    need(dense_t, {cheb_resolve::LEVELS, 4 * deg_max + 1}, fn, "dense_t");
    // The tables' rows are read as contiguous runs (cheb_resolve::matvec).
    for (const auto* t : {&cmap, &vander, &curvm})
        if (t->stride(2) != 1) throw std::invalid_argument("chebyshev_search: the tables' rows must be contiguous");
}

}  // namespace

void register_search(nb::module_& m) {
    m.def(
        "chebyshev_search",
        [](NpIn<double, 2> iv, NpIn<std::int64_t, 1> col, NpIn<double, 2> cuts, NpIn<double, 2> excl,
           NpIn<double, 2> sing, NpIn<double, 4> pcoef, bool sets, bool spacing, nb::tuple evaluators,
           nb::object generated, double resolution, double joint_res, double tol, double rtol, double xtol,
           double gap, bool model, int refine, bool interpolate, NpIn<double, 1> nodes, NpIn<double, 3> cmap,
           NpIn<double, 3> vander, NpIn<double, 2> markov, NpIn<double, 3> curvm, NpIn<double, 2> dense_t) {
            const char* fn = "chebyshev_search";
            need(iv, {-1, 2}, fn, "intervals");
            const idx nk = static_cast<idx>(iv.shape(0));
            need(col, {nk}, fn, "columns");
            need(cuts, {nk, -1}, fn, "cuts");
            need(excl, {8, -1}, fn, "excluded");
            const bool plane = sets || spacing;
            if (plane) {
                need(sing, {2, 4}, fn, "singular");
                need(pcoef, {2, 6, 2, 3}, fn, "plane_coefficients");
            }
            check_tables(nodes, cmap, vander, markov, curvm, dense_t);
            if (evaluators.size() != 3) throw std::invalid_argument("chebyshev_search: evaluators must be 3 entries");
            Mixed ev;
            bool any_c = false;
            for (int k = 0; k < 3; ++k) {
                ev.py[k] = nb::borrow(evaluators[k]);
                ev.is_py[k] = !ev.py[k].is_none();
                if (ev.is_py[k] && !PyCallable_Check(ev.py[k].ptr()))
                    throw std::invalid_argument("chebyshev_search: each evaluator must be None or a callable");
                any_c |= !ev.is_py[k];
            }
            for (idx i = 0; i < nk; ++i) {
                const std::int64_t k = col.data()[i * col.stride(0)];
                if (k < 0 || ((plane || any_c) && k >= 8))
                    throw std::invalid_argument("chebyshev_search: columns must be in 0..7 (non-negative without a plane)");
            }
            Generated gen;
            int steps[3] = {2, 6, 12};
            View<const double, 2> arm_off;
            View<const double, 4> joint_coef;
            bool plain = true;
            if (any_c) {
                if (generated.is_none()) throw std::invalid_argument("chebyshev_search: generated inputs needed");
                auto gt = nb::cast<nb::tuple>(generated);
                if (gt.size() != 8) throw std::invalid_argument("chebyshev_search: generated must be 8 entries");
                auto coef = nb::cast<NpIn<double, 2>>(gt[0]);
                auto cos26 = nb::cast<NpIn<double, 2>>(gt[1]);
                auto theta4 = nb::cast<NpIn<double, 1>>(gt[2]);
                auto start = nb::cast<NpIn<double, 1>>(gt[3]);
                auto params = nb::cast<NpIn<double, 1>>(gt[4]);
                auto ao = nb::cast<NpIn<double, 2>>(gt[5]);
                auto jc = nb::cast<NpIn<double, 4>>(gt[6]);
                auto st = nb::cast<nb::tuple>(gt[7]);
                need(coef, {8, 36}, fn, "coef");
                need(cos26, {8, 2}, fn, "cos26");
                need(theta4, {8}, fn, "theta4");
                need(start, {7}, fn, "q_start");
                plain = ao.shape(0) == 0;
                if (!plain) {
                    need(ao, {4, 7}, fn, "arm_offsets");
                    need(jc, {8, 6, 2, 3}, fn, "joint_coef");
                    arm_off = view(ao);
                    joint_coef = view(jc);
                }
                for (int k = 0; k < 3; ++k) steps[k] = nb::cast<int>(st[k]);
                gen.coef = contiguous(view(coef));
                gen.cos = contiguous(view(cos26));
                gen.th = contiguous(view(theta4));
                gen.start = contiguous(view(start));
                gen.par = contiguous(view(params));
            }
            int status = FOUND;
            cheb_resolve::Pieces d;
            cheb_select::Candidates cand;
            cheb_select::Info info;
            Setup su;
            {
                nb::gil_scoped_release release;
                ccall::casadi_work_fn wk[3] = {nullptr, nullptr, nullptr};
                for (int k = 0; k < 3 && any_c; ++k) {
                    if (ev.is_py[k]) continue;
                    ev.c.fns[k] = usable(steps[k], k == search_eval::DERIV, &wk[k]);
                    if (!ev.c.fns[k]) status = NOT_COMPILED;
                }
                if (!(std::isfinite(resolution) && resolution > 0 && (!spacing || (std::isfinite(joint_res) &&
                                                                                    joint_res > 0))))
                    status = BAD_RESOLUTION;
                if (status == FOUND && any_c) {
                    std::vector<ccall::casadi_work_fn> works;
                    for (int k = 0; k < 3; ++k)
                        if (wk[k]) works.push_back(wk[k]);
                    gen.cl = std::make_unique<ccall::Caller>(works, gen.zeros.data(), gen.start.data(), gen.par.data());
                    ccall::Caller& cl = *gen.cl;
                    const idx e8[2] = {8, 36}, s8[2] = {36, 1}, e2[2] = {8, 2}, s2[2] = {2, 1}, e1[1] = {8}, s1[1] = {1};
                    cl.coef = View<const double, 2>(gen.coef.data(), e8, s8);
                    cl.cos26 = View<const double, 2>(gen.cos.data(), e2, s2);
                    cl.theta4 = View<const double, 1>(gen.th.data(), e1, s1);
                    if (!plain) {
                        ccall::Offsets& o = cl.offsets;
                        o.plain = false;
                        o.coef = joint_coef;
                        for (int i = 0; i < 7; ++i) {
                            o.sign[i] = arm_off(0, i);
                            o.offset[i] = arm_off(1, i);
                            o.lower[i] = arm_off(2, i);
                            o.upper[i] = arm_off(3, i);
                        }
                    }
                    ev.c.cl = &cl;
                }
                if (status == FOUND) {
                    std::vector<double> p_lo, p_hi;
                    std::vector<std::int64_t> p_g;
                    if (sets) {
                        const idx ew = static_cast<idx>(excl.shape(1));
                        const idx cap = 4 * (nk * (5 + 2 * ew) + 1);  // at most 5 + 2 E parts per interval, 4 ways each
                        Buf<double, 1> b_lo({cap}), b_hi({cap});
                        Buf<std::int64_t, 1> b_g({cap});
                        const idx np_ = cheb_resolve::search_pieces(view(iv), view(col), view(excl), view(sing),
                                                                    view(pcoef), gap, b_lo.v, b_hi.v, b_g.v);
                        for (idx i = 0; i < np_; ++i) {
                            p_lo.push_back(b_lo.v(i));
                            p_hi.push_back(b_hi.v(i));
                            p_g.push_back(b_g.v(i));
                        }
                    } else {
                        const View<const double, 2> ivv = view(iv);
                        const idx e1[1] = {nk}, s1[1] = {ivv.stride[0]};
                        cheb_resolve::split_pieces(View<const double, 1>(ivv.data, e1, s1),
                                                   View<const double, 1>(ivv.data + ivv.stride[1], e1, s1), view(col),
                                                   view(cuts), p_lo, p_hi, p_g);
                    }
                    for (std::size_t i = 0; i < p_lo.size(); ++i) {
                        if (p_hi[i] - p_lo[i] > 0) {
                            su.w_lo.push_back(p_lo[i]);
                            su.w_hi.push_back(p_hi[i]);
                            su.w_g.push_back(p_g[i]);
                        } else {
                            su.z_lo.push_back(p_lo[i]);
                            su.z_g.push_back(p_g[i]);
                        }
                    }
                    if (p_lo.empty()) status = NO_PIECES;
                }
                if (status == FOUND) {
                    View<const double, 5> rcoef;
                    if (spacing) {  // the plane of one pose, as joint_rates takes it: (1, 2, 6, 2, 3)
                        const View<const double, 4> pc = view(pcoef);
                        const idx rext[5] = {1, 2, 6, 2, 3};
                        const idx rstr[5] = {0, pc.stride[0], pc.stride[1], pc.stride[2], pc.stride[3]};
                        rcoef = View<const double, 5>(pc.data, rext, rstr);
                    }
                    const int kind = model ? search_eval::MODEL : search_eval::FULL;
                    status = cheb_resolve::resolve_pieces(ev, kind, spacing ? &rcoef : nullptr, su.w_lo.data(),
                                                          su.w_hi.data(), su.w_g.data(),
                                                          static_cast<idx>(su.w_lo.size()), tol, resolution, joint_res,
                                                          view(nodes), view(cmap), d);
                    if (status == FOUND && !interpolate) {
                        status = cheb_select::select_candidates(ev, model, refine, d, su.z_lo.data(), su.z_g.data(),
                                                                static_cast<idx>(su.z_lo.size()), rtol, xtol,
                                                                view(vander), view(markov), view(curvm), view(dense_t),
                                                                cand, info);
                        if (status == FOUND && model && info.deviation > rtol) status = MODEL_BROKEN;
                    }
                }
            }
            if (ev.error) std::rethrow_exception(ev.error);
            const auto counts = nb::make_tuple(ev.count[0], ev.count[1], ev.count[2]);
            if (interpolate) {
                const idx np_ = status == FOUND ? d.size() : 0, nz = status == FOUND ? su.z_lo.size() : 0;
                View<double, 1> vlo, vhi, vz;
                View<std::int64_t, 1> vg, vdeg, vzg;
                View<double, 2> vc;
                View<bool, 1> vu;
                auto alo = new_array<double, 1>({np_}, &vlo);
                auto ahi = new_array<double, 1>({np_}, &vhi);
                auto ag = new_array<std::int64_t, 1>({np_}, &vg);
                auto adeg = new_array<std::int64_t, 1>({np_}, &vdeg);
                auto ac = new_array<double, 2>({np_, cheb_resolve::MAX_DEGREE + 1}, &vc);
                auto au = new_array<bool, 1>({np_}, &vu);
                auto az = new_array<double, 1>({nz}, &vz);
                auto azg = new_array<std::int64_t, 1>({nz}, &vzg);
                for (idx i = 0; i < np_; ++i) {
                    vlo(i) = d.lo[i];
                    vhi(i) = d.hi[i];
                    vg(i) = d.g[i];
                    vdeg(i) = d.deg[i];
                    vu(i) = d.unres[i];
                    for (int k = 0; k <= cheb_resolve::MAX_DEGREE; ++k) vc(i, k) = d.coef(i)[k];
                }
                for (idx i = 0; i < nz; ++i) {
                    vz(i) = su.z_lo[i];
                    vzg(i) = su.z_g[i];
                }
                return nb::make_tuple(status, counts, alo, ahi, ag, adeg, ac, au, az, azg);
            }
            const bool ok = status == FOUND || status == MODEL_BROKEN;
            const idx nc = ok ? info.candidates : 0;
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
            const bool has = ok && nc > 0;
            return nb::make_tuple(status, counts, has ? cand.x[b] : NAN, has ? cand.g[b] : -1,
                                  has ? cand.v[b] : NAN, info.piece_lo, info.piece_hi, info.degree, info.error,
                                  info.pieces, info.unresolved, ax, ag, av, info.excluded, info.deviation);
        },
        nb::arg("intervals"), nb::arg("columns"), nb::arg("cuts"), nb::arg("excluded"), nb::arg("singular"),
        nb::arg("plane_coefficients"), nb::arg("sets"), nb::arg("spacing"), nb::arg("evaluators"),
        nb::arg("generated").none(), nb::arg("resolution"), nb::arg("joint_resolution"), nb::arg("tol"),
        nb::arg("rtol"), nb::arg("xtol"), nb::arg("gap"), nb::arg("model"), nb::arg("refine"),
        nb::arg("interpolate"), nb::arg("nodes"), nb::arg("cmap"), nb::arg("vander"), nb::arg("markov"),
        nb::arg("curvm"), nb::arg("dense_t"),
        "The Chebyshev search of one task (armangle.chebyshev.native_search): its pieces from feasible "
        "sets (sets: split at the plane's singular points, excluded points and near-singular arm angles) "
        "or from intervals and cuts; its values from evaluators (model, derivative, objective), each a "
        "callable (psi (n,), column (n,)) -> (n,) or None for the generated C (generated: coef, cos26, "
        "theta4, q_start, params, arm_offsets, joint_coef and the (model, derivative, objective) step "
        "counts). Returns (status, columns per kind, arm angle, column, value, piece lo, piece hi, "
        "degree, error, pieces, unresolved, candidates' x, column, value, excluded, model deviation), "
        "or with interpolate (status, columns per kind, lo, hi, column, degree, coefficients, unresolved, "
        "points, their columns); status 0: found, 2 a value not finite, 3 no piece, 4 the model broke "
        "its bound (the result is still given), 5 a bad resolution, 6 an objective not compiled in.");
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
                                  cheb_resolve::MAX_DEGREE, cheb_select::SECANT_STEPS, cheb_select::MAX_ITER,
                                  cheb_select::POLISH_STEPS);
        },
        "(LEVELS, START_DEGREE, MAX_DEPTH, MAX_DEGREE, SECANT_STEPS, MAX_ITER, POLISH_STEPS) of the native "
        "search.");
}

}  // namespace armangle
