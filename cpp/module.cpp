// armangle._core: the native core. Each bind_<topic>.cpp defines register_<topic>(m); this
// file only calls them, so that adding a topic touches its own file and this list.
#include <nanobind/nanobind.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/vector.h>

#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

#include "parallel.hpp"

namespace nb = nanobind;

namespace armangle {
void register_objectives(nb::module_& m);
void register_plane(nb::module_& m);
void register_singular(nb::module_& m);
void register_feasible(nb::module_& m);
void register_ik(nb::module_& m);
void register_packed(nb::module_& m);
void register_nearest(nb::module_& m);
void register_search(nb::module_& m);
void register_gjk(nb::module_& m);
void register_collision(nb::module_& m);
}  // namespace armangle

NB_MODULE(_core, m) {
    m.doc() = "armangle's native core: the compiled kernels and the generated objectives.";
    armangle::register_objectives(m);
    armangle::register_plane(m);
    armangle::register_singular(m);
    armangle::register_feasible(m);
    armangle::register_ik(m);
    armangle::register_packed(m);
    armangle::register_nearest(m);
    armangle::register_search(m);
    armangle::register_gjk(m);
    armangle::register_collision(m);
    // The batch entries' default thread count, read once, here at import (cpp/parallel.hpp).
    m.def("default_threads", &armangle::parallel::default_threads,
          "The batch entries' thread count for threads=0: ARMANGLE_THREADS if it is a positive "
          "integer, else the CPUs this process may use (its affinity mask), read at import.");
    m.attr("DEFAULT_THREADS") = armangle::parallel::default_threads();
    m.attr("MIN_POSES_PER_THREAD") = armangle::parallel::MIN_POSES_PER_THREAD;
    m.attr("MIN_SOLUTIONS_PER_THREAD") = armangle::parallel::MIN_SOLUTIONS_PER_THREAD;
    m.def(
        "parallel_parts",
        [](armangle::idx n, long long threads, armangle::idx min_per_thread, armangle::idx fail_at) {
            using armangle::idx;
            const int nt = armangle::parallel::thread_count(threads, "parallel_parts");
            std::vector<std::pair<idx, idx>> parts;
            std::mutex lock;
            {
                nb::gil_scoped_release release;
                armangle::parallel::parallel_for(n, nt, min_per_thread, [&](idx a, idx b) {
                    {
                        const std::lock_guard<std::mutex> hold(lock);
                        parts.emplace_back(a, b);
                    }
                    if (a <= fail_at && fail_at < b)
                        throw std::runtime_error("parallel_parts: part " + std::to_string(a) + ".." +
                                                 std::to_string(b) + " failed");
                });
            }
            std::sort(parts.begin(), parts.end());
            return parts;
        },
        nb::arg("n"), nb::arg("threads"), nb::arg("min_per_thread"), nb::arg("fail_at") = -1,
        "The parts (first, stop) parallel_for (cpp/parallel.hpp) runs [0, n) in, sorted, for its "
        "tests; the part holding entry fail_at raises RuntimeError (rethrown here once every "
        "part has run).");
}
