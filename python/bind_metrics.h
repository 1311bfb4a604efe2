// The metric bindings of the `lt3d` Python package (python/bind_metrics.cc).
#pragma once

#include <pybind11/pybind11.h>

namespace lt3d::python {

// Adds the submodules _tapvid, _tapvid3d and _metrics (wrapped by lt3d/tapvid.py, tapvid3d.py
// and metrics.py, which hold the official signatures' defaults and the docstrings).
void BindMetrics(pybind11::module_& m);

}  // namespace lt3d::python
