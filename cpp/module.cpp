// armangle._core: the native core. Each bind_<topic>.cpp defines register_<topic>(m); this
// file only calls them, so that adding a topic touches its own file and this list.
#include <nanobind/nanobind.h>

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
    // The batch entries' default thread count, read once, here at import (cpp/parallel.hpp).
    m.def("default_threads", &armangle::parallel::default_threads,
          "The batch entries' thread count for threads=0: ARMANGLE_THREADS if it is a positive "
          "integer, else the CPUs this process may use (its affinity mask), read at import.");
    m.attr("DEFAULT_THREADS") = armangle::parallel::default_threads();
}
