// Bindings of the search kernels (cpp/search*.hpp) into armangle._core.
#include "bind.hpp"

namespace armangle {

void register_search(nb::module_& m) { (void)m; }

}  // namespace armangle
