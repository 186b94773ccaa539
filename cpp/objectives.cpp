// The arm-angle objectives generated as C by CasADi (cpp/generated/, written by
// armangle._codegen), compiled into this module: their addresses and work sizes for the
// compiled search, and a column-by-column evaluation for the Python side.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind.hpp"

extern "C" {
typedef int (*casadi_fn)(const double** arg, double** res, long long* iw, double* w, int mem);
typedef int (*casadi_work_fn)(long long* sz_arg, long long* sz_res, long long* sz_iw, long long* sz_w);
typedef long long (*casadi_count_fn)(void);

#define ARMANGLE_DECLARE(name)                                                              \
    int name(const double** arg, double** res, long long* iw, double* w, int mem);           \
    int name##_work(long long* sz_arg, long long* sz_res, long long* sz_iw, long long* sz_w); \
    long long name##_n_in(void);                                                             \
    long long name##_n_out(void);

ARMANGLE_DECLARE(arm_angle_objective_s2)
ARMANGLE_DECLARE(arm_angle_objective_s6_d)
ARMANGLE_DECLARE(arm_angle_objective_s12)
ARMANGLE_DECLARE(attitude_disturbance_s12)
}

namespace armangle {

namespace {

struct Generated {
    const char* name;
    int n_steps;
    bool derivative;
    casadi_fn fn;
    casadi_work_fn work;
    casadi_count_fn n_in;
    casadi_count_fn n_out;
};

#define ARMANGLE_ENTRY(name, steps, deriv) \
    Generated{#name, steps, deriv, &name, &name##_work, &name##_n_in, &name##_n_out}

const Generated kGenerated[] = {
    ARMANGLE_ENTRY(arm_angle_objective_s2, 2, false),
    ARMANGLE_ENTRY(arm_angle_objective_s6_d, 6, true),
    ARMANGLE_ENTRY(arm_angle_objective_s12, 12, false),
};

const Generated& find(int n_steps, bool derivative) {
    for (const auto& g : kGenerated)
        if (g.n_steps == n_steps && g.derivative == derivative) return g;
    throw std::invalid_argument("no generated objective with n_steps=" + std::to_string(n_steps) +
                                " derivative=" + (derivative ? "True" : "False"));
}

}  // namespace

void register_objectives(nb::module_& m) {
    m.def(
        "evaluate_disturbance",
        [](NpIn<double, 2> q_start, NpIn<double, 2> q_end, NpIn<double, 1> params, NpOut<double, 1> norm,
           NpOut<double, 2> dq, NpOut<double, 2> quat) {
            const idx n = static_cast<idx>(q_end.shape(0));
            auto need = [&](bool ok, const char* what) {
                if (!ok) throw std::invalid_argument(std::string("evaluate_disturbance: ") + what);
            };
            need(q_end.shape(1) == 7 && q_end.stride(1) == 1, "q_end must be (n, 7) with contiguous rows");
            need((q_start.shape(0) == 1 || q_start.shape(0) == (size_t)n) && q_start.shape(1) == 7 &&
                     q_start.stride(1) == 1,
                 "q_start must be (1, 7) or (n, 7) with contiguous rows");
            need(params.stride(0) == 1, "params must be contiguous");
            need(norm.shape(0) == (size_t)n && dq.shape(0) == (size_t)n && dq.shape(1) == 3 &&
                     quat.shape(0) == (size_t)n && quat.shape(1) == 4 && dq.stride(1) == 1 && quat.stride(1) == 1,
                 "outputs must be (n,), (n, 3), (n, 4) with contiguous rows");
            long long sz[4] = {0, 0, 0, 0};
            attitude_disturbance_s12_work(&sz[0], &sz[1], &sz[2], &sz[3]);
            std::vector<const double*> arg(static_cast<size_t>(sz[0] > 3 ? sz[0] : 3));
            std::vector<double*> res(static_cast<size_t>(sz[1] > 3 ? sz[1] : 3));
            std::vector<long long> iw(static_cast<size_t>(sz[2] > 0 ? sz[2] : 1));
            std::vector<double> w(static_cast<size_t>(sz[3] > 0 ? sz[3] : 1));
            int status = 0;
            {
                nb::gil_scoped_release release;
                const bool shared = q_start.shape(0) == 1;
                for (idx i = 0; i < n; ++i) {
                    arg[0] = q_start.data() + (shared ? 0 : i * q_start.stride(0));
                    arg[1] = q_end.data() + i * q_end.stride(0);
                    arg[2] = params.data();
                    res[0] = norm.data() + i * norm.stride(0);
                    res[1] = dq.data() + i * dq.stride(0);
                    res[2] = quat.data() + i * quat.stride(0);
                    if (attitude_disturbance_s12(arg.data(), res.data(), iw.data(), w.data(), 0) != 0) status = 1;
                }
            }
            if (status != 0) throw std::runtime_error("the generated disturbance reported a failure");
        },
        nb::arg("q_start"), nb::arg("q_end"), nb::arg("params"), nb::arg("delta_q_norm"), nb::arg("delta_q"),
        nb::arg("quat"),
        "The 12-step disturbance of the straight joint moves q_start -> q_end (n rows) into the outputs.");
    m.def(
        "objective_variants",
        []() {
            std::vector<std::tuple<int, bool>> out;
            for (const auto& g : kGenerated) out.emplace_back(g.n_steps, g.derivative);
            return out;
        },
        "The (Magnus steps, derivative) variants of the arm-angle objective compiled in.");
    m.def(
        "objective_function",
        [](int n_steps, bool derivative) {
            const Generated& g = find(n_steps, derivative);
            long long sz[4] = {0, 0, 0, 0};
            if (g.work(&sz[0], &sz[1], &sz[2], &sz[3]) != 0) throw std::runtime_error("work sizes");
            return std::make_tuple(reinterpret_cast<std::uintptr_t>(g.fn), sz[0], sz[1], sz[2], sz[3],
                                   g.n_in(), g.n_out());
        },
        nb::arg("n_steps"), nb::arg("derivative"),
        "(address, sz_arg, sz_res, sz_iw, sz_w, n_in, n_out) of a generated objective: the C "
        "function int f(const double** arg, double** res, long long* iw, double* w, int mem).");
    m.def(
        "evaluate_objective",
        [](int n_steps, bool derivative, NpIn<double, 1> psi, NpIn<double, 2> coef, NpIn<double, 2> cos26,
           NpIn<double, 1> theta4, NpIn<double, 2> qoff, NpIn<double, 2> start, NpIn<double, 1> params,
           NpOut<double, 1> f, NpOut<double, 1> df) {
            const Generated& g = find(n_steps, derivative);
            const idx n = static_cast<idx>(psi.shape(0));
            auto need = [&](bool ok, const char* what) {
                if (!ok) throw std::invalid_argument(std::string("evaluate_objective: ") + what);
            };
            need(coef.shape(0) == (size_t)n && coef.shape(1) == 36, "coef must be (n, 36)");
            need(cos26.shape(0) == (size_t)n && cos26.shape(1) == 2, "cos26 must be (n, 2)");
            need(theta4.shape(0) == (size_t)n, "theta4 must be (n,)");
            need(qoff.shape(0) == (size_t)n && qoff.shape(1) == 7, "q_offset must be (n, 7)");
            need((start.shape(0) == 1 || start.shape(0) == (size_t)n) && start.shape(1) == 7,
                 "q_start must be (1, 7) or (n, 7)");
            need(f.shape(0) == (size_t)n && (!derivative || df.shape(0) == (size_t)n), "outputs must be (n,)");
            need(coef.stride(1) == 1 && cos26.stride(1) == 1 && qoff.stride(1) == 1 && start.stride(1) == 1 &&
                     params.stride(0) == 1,
                 "rows must be contiguous");
            long long sz[4] = {0, 0, 0, 0};
            g.work(&sz[0], &sz[1], &sz[2], &sz[3]);
            std::vector<const double*> arg(static_cast<size_t>(sz[0] > 7 ? sz[0] : 7));
            std::vector<double*> res(static_cast<size_t>(sz[1] > 2 ? sz[1] : 2));
            std::vector<long long> iw(static_cast<size_t>(sz[2] > 0 ? sz[2] : 1));
            std::vector<double> w(static_cast<size_t>(sz[3] > 0 ? sz[3] : 1));
            double scal[3];
            int status = 0;
            {
                nb::gil_scoped_release release;
                const bool shared = start.shape(0) == 1 && n != 1;
                for (idx i = 0; i < n; ++i) {
                    scal[0] = psi.data()[i * psi.stride(0)];
                    arg[0] = &scal[0];
                    arg[1] = coef.data() + i * coef.stride(0);
                    arg[2] = cos26.data() + i * cos26.stride(0);
                    scal[1] = theta4.data()[i * theta4.stride(0)];
                    arg[3] = &scal[1];
                    arg[4] = qoff.data() + i * qoff.stride(0);
                    arg[5] = start.data() + (shared ? 0 : i * start.stride(0));
                    arg[6] = params.data();
                    res[0] = f.data() + i * f.stride(0);
                    res[1] = derivative ? df.data() + i * df.stride(0) : nullptr;
                    if (g.fn(arg.data(), res.data(), iw.data(), w.data(), 0) != 0) status = 1;
                }
            }
            if (status != 0) throw std::runtime_error("a generated objective reported a failure");
        },
        nb::arg("n_steps"), nb::arg("derivative"), nb::arg("psi"), nb::arg("coef"), nb::arg("cos26"),
        nb::arg("theta4"), nb::arg("q_offset"), nb::arg("q_start"), nb::arg("params"), nb::arg("f"),
        nb::arg("df"),
        "The generated objective at n columns, into f (and df): psi (n,), coef (n, 36), cos26 "
        "(n, 2), theta4 (n,), q_offset (n, 7), q_start (1, 7) shared or (n, 7), params (P,).");
}

}  // namespace armangle
