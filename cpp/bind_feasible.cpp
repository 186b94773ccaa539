// Bindings of the feasible kernels (cpp/feasible*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_feasible(nb::module_& m) { (void)m; }

}  // namespace armangle
