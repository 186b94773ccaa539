// Bindings of the ik kernels (cpp/ik*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_ik(nb::module_& m) { (void)m; }

}  // namespace armangle
