// Bindings of the plane kernels (cpp/plane*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_plane(nb::module_& m) { (void)m; }

}  // namespace armangle
