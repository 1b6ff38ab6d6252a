#include "bindings.h"

namespace asyncrl::python {
void BindVector(pybind11::module_&) {}
}  // namespace asyncrl::python
