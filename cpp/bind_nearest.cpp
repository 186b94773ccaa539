// Bindings of the nearest kernels (cpp/nearest*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_nearest(nb::module_& m) { (void)m; }

}  // namespace armangle
