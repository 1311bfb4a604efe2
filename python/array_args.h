// Checking and reading the numpy arguments of the Python bindings (python/): every array argument
// is matched against a symbolic shape such as (n, t, 3), whose names bind on first use, so that a
// mismatch raises ValueError naming the argument, the shape found and the one expected with the
// sizes bound so far (`gt_tracks: shape (5, 7, 2) found, expected (n, t, 3) = (5, 7, 3)`); a
// wrong dtype raises TypeError naming the argument, the dtype found and those accepted.
//
// Reading never copies an array that already is C-contiguous in the dtype the kernel reads
// (numpy copies only strided views or other dtypes). Coordinates are float32 or float64; flags
// (occlusion, validity) bool, integer or floating (non-zero is true); frame indices integer or
// floating (rounded to the nearest integer, as the references do).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>  // every binding file: one set of std:: casters (ODR)

namespace lt3d::python {

namespace py = pybind11;

// One axis of an expected shape: a fixed size, or a name bound by the first array that has it.
struct Axis {
  Axis(int64_t size) : size(size) {}  // NOLINT: literal sizes read as axes, e.g. {"n", "t", 3}
  Axis(const char* name) : name(name) {}  // NOLINT
  int64_t size = -1;
  std::string name;
};

// Binds axis names across the arguments of one call.
class ShapeChecker {
 public:
  // Converts `object` to an ndarray (AsArray) and checks its rank and sizes against
  // `shape`, binding names on first use. Throws ValueError (py::value_error) on a mismatch.
  py::array Check(py::handle object, const char* arg, const std::vector<Axis>& shape);
  // The size bound to `name` (-1 when unbound).
  int64_t Size(const std::string& name) const;
  void Bind(const std::string& name, int64_t size) { sizes_[name] = size; }

 private:
  std::string Describe(const std::vector<Axis>& shape) const;
  std::map<std::string, int64_t> sizes_;
};

// `object` as an ndarray: itself when it is a numpy.ndarray, else numpy.asarray(object); a
// TypeError naming `arg` when numpy cannot read it.
py::array AsArray(py::handle object, const char* arg);

// "(5, 7, 2)".
std::string ShapeString(const py::array& array);

// TypeError unless `array` holds float32 or float64.
void RequireReal(const py::array& array, const char* arg);
// True when the array is float64 (RequireReal first).
bool IsDouble(const py::array& array);

// A C-contiguous array of Real with `array`'s values (no copy when it already is one).
template <typename Real>
py::array_t<Real, py::array::c_style> ReadReal(const py::array& array, const char* arg) {
  RequireReal(array, arg);
  return py::array_t<Real, py::array::c_style | py::array::forcecast>::ensure(array);
}

// A C-contiguous uint8 array with 1 where `array` is non-zero (a contiguous bool array is viewed,
// not copied). TypeError unless bool, integer or floating.
py::array_t<uint8_t, py::array::c_style> ReadFlags(const py::array& array, const char* arg);

// Rounded integer frame indices, each checked to lie in [0, num_frames) (ValueError naming the
// argument, the first index outside and the range). TypeError unless integer or floating.
std::vector<int32_t> ReadFrameIndices(const py::array& array, const char* arg, int64_t num_frames);

// numpy.transpose(array, axes): a view, never a copy.
py::array Transposed(const py::array& array, const std::vector<int>& axes);

// A float64 numpy array of the given shape filled from `values` (row-major).
py::array_t<double> ToArray(const std::vector<double>& values, const std::vector<py::ssize_t>& shape);

// Runs fn() without the GIL, on at most `threads` TBB workers (0 = every core; more than the
// cores is clamped to them). ValueError for a negative count.
void RunReleased(int threads, const std::function<void()>& fn);

}  // namespace lt3d::python
