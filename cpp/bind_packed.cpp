// Bindings of the packed kernels (cpp/packed*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_packed(nb::module_& m) { (void)m; }

}  // namespace armangle
