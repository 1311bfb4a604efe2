// The data bindings of the `lt3d` Python package (python/bind_data.cc): sequences of every loader
// as numpy arrays, lifting, evaluation and results bundles.
#pragma once

#include <pybind11/pybind11.h>

namespace lt3d::python {

// Adds Sequence, TrackSet, open, open_scene_flow, lift, evaluate, load_results and write_synth
// to the extension module (lt3d/__init__.py re-exports them with their docstrings).
void BindData(pybind11::module_& m);

}  // namespace lt3d::python
