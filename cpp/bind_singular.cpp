// Bindings of the singular kernels (cpp/singular*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_singular(nb::module_& m) { (void)m; }

}  // namespace armangle
