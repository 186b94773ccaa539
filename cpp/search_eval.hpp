// Where the Chebyshev search (cheb_resolve.hpp, cheb_select.hpp) gets its values: an
// Evaluator answers a batch of columns (arm angle, column index) of one kind, the model, the
// derivative or the objective. The loop asks in batches, in the order the numpy search it
// follows makes its calls (tests/oracles), so that a Python callable sees the same batches;
// the generated C (CEval) answers them column by column. bind_search.cpp adds the Evaluator
// that calls Python, holding the GIL only around each call.
#pragma once

#include <cmath>
#include <cstdint>

#include "ccall.hpp"
#include "common.hpp"

namespace armangle::search_eval {

// The kinds of value: the sampled model, its derivative in psi (the refinement's), the objective.
enum Kind : int { MODEL = 0, DERIV = 1, FULL = 2 };

// Statuses shared by the loop (0: go on).
enum : int {
    OK = 0,
    NOT_FINITE = 2,  // a model or objective value not finite
    FAILED = 8,      // the callable raised (the binding rethrows its exception)
};

struct Evaluator {
    // Columns answered per kind.
    std::int64_t count[3] = {0, 0, 0};
    virtual ~Evaluator() = default;
    // The values of kind at n columns (x[i], g[i]) into out.
    virtual int raw(int kind, const double* x, const std::int64_t* g, idx n, double* out) = 0;
    // raw, counted, with the numpy search's check: every model and objective value finite
    // (a derivative is not checked: the refinement tests it).
    int eval(int kind, const double* x, const std::int64_t* g, idx n, double* out) {
        if (n <= 0) return OK;
        count[kind] += n;
        const int s = raw(kind, x, g, n, out);
        if (s != OK) return s;
        if (kind != DERIV)
            for (idx i = 0; i < n; ++i)
                if (!std::isfinite(out[i])) return NOT_FINITE;
        return OK;
    }
};

// The generated C functions fns[kind] (the derivative's second output for DERIV), column by
// column through one Caller.
struct CEval {
    ccall::casadi_fn fns[3] = {nullptr, nullptr, nullptr};
    ccall::Caller* cl = nullptr;
    void run(int kind, const double* x, const std::int64_t* g, idx n, double* out) const {
        for (idx i = 0; i < n; ++i) {
            const double v = ccall::column_value(fns[kind], *cl, x[i], g[i]);
            out[i] = kind == DERIV ? cl->scal[2] : v;
        }
    }
};

}  // namespace armangle::search_eval
