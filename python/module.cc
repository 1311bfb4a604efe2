// The extension module `lt3d._lt3d`: lt3d's library calls for Python. lt3d's known errors become
// Python exceptions: InvalidArgument -> ValueError, FormatError -> lt3d.FormatError (a
// ValueError), IoError -> lt3d.IoError (an OSError); an argument pybind11 cannot convert -> TypeError.
#include <pybind11/pybind11.h>

#include "core/error.h"
#include "core/parallel.h"
#include "python/bind_data.h"
#include "python/bind_metrics.h"

namespace py = pybind11;

PYBIND11_MODULE(_lt3d, m) {
  m.doc() = "lt3d's C++ library (use the lt3d package, not this module)";
  py::register_exception<lt3d::FormatError>(m, "FormatError", PyExc_ValueError);
  py::register_exception<lt3d::IoError>(m, "IoError", PyExc_OSError);
  py::register_exception_translator([](std::exception_ptr error) {
    try {
      if (error) std::rethrow_exception(error);
    } catch (const lt3d::InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const py::cast_error& e) {
      // An argument of the wrong Python type (pybind11 reports those as RuntimeError).
      PyErr_SetString(PyExc_TypeError, e.what());
    }
  });
  m.def("set_num_threads", &lt3d::SetNumThreads, py::arg("n"),
        "Limits lt3d's worker threads for every later call (0 = all cores); returns the count.");
  m.def("num_threads", &lt3d::NumThreads, "The worker threads lt3d's parallel loops use.");
  lt3d::python::BindMetrics(m);
  lt3d::python::BindData(m);
}
