#include "python/array_args.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <fmt/format.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

namespace lt3d::python {

namespace {

// numpy, imported once: a call reads several arrays, and each import is a dictionary lookup and
// a reference count. Never released, so that no destructor runs after the interpreter's end.
const py::module_& Numpy() {
  static const auto* numpy = new py::module_(py::module_::import("numpy"));
  return *numpy;
}

// Whether `object` is a numpy.ndarray itself (not a subclass, which numpy.asarray would turn
// into one): such an array needs no conversion.
bool IsPlainNdarray(py::handle object) {
  static const auto* ndarray = new py::object(Numpy().attr("ndarray"));
  return Py_TYPE(object.ptr()) == reinterpret_cast<PyTypeObject*>(ndarray->ptr());
}

char Kind(const py::array& array) { return array.dtype().kind(); }

std::string DtypeName(const py::array& array) { return py::str(array.dtype()).cast<std::string>(); }

}  // namespace

py::array AsArray(py::handle object, const char* arg) {
  if (IsPlainNdarray(object)) return py::reinterpret_borrow<py::array>(object);
  try {
    return Numpy().attr("asarray")(object);
  } catch (py::error_already_set& e) {
    throw py::type_error(fmt::format("{}: cannot be read as an array ({})", arg, e.what()));
  }
}

std::string ShapeString(const py::array& array) {
  std::string out = "(";
  for (py::ssize_t k = 0; k < array.ndim(); ++k) {
    if (k > 0) out += ", ";
    out += std::to_string(array.shape(k));
  }
  if (array.ndim() == 1) out += ",";
  return out + ")";
}

int64_t ShapeChecker::Size(const std::string& name) const {
  auto it = sizes_.find(name);
  return it == sizes_.end() ? -1 : it->second;
}

std::string ShapeChecker::Describe(const std::vector<Axis>& shape) const {
  std::string names = "(", sizes = "(";
  bool all_known = true;
  for (size_t k = 0; k < shape.size(); ++k) {
    const std::string sep = k > 0 ? ", " : "";
    const int64_t size = shape[k].name.empty() ? shape[k].size : Size(shape[k].name);
    names += sep + (shape[k].name.empty() ? std::to_string(shape[k].size) : shape[k].name);
    sizes += sep + (size >= 0 ? std::to_string(size) : shape[k].name);
    all_known = all_known && size >= 0;
  }
  const std::string tail = shape.size() == 1 ? ",)" : ")";
  names += tail;
  sizes += tail;
  // Only add the bound sizes when they say more than the names.
  return names == sizes ? names : names + " = " + sizes;
}

py::array ShapeChecker::Check(py::handle object, const char* arg, const std::vector<Axis>& shape) {
  if (object.is_none()) throw py::type_error(fmt::format("{}: expected an array, got None", arg));
  py::array array = AsArray(object, arg);
  // sizes_ changes only after every axis matched, so a message built at a throw describes the
  // shape expected before this argument.
  if (array.ndim() != static_cast<py::ssize_t>(shape.size())) {
    throw py::value_error(fmt::format("{}: shape {} found, expected {} ({} axes, not {})",
                                      arg,
                                      ShapeString(array),
                                      Describe(shape),
                                      shape.size(),
                                      array.ndim()));
  }
  // Bind the new names only once every fixed or bound axis matched, so the message of a
  // mismatch describes the shape expected before this argument.
  std::map<std::string, int64_t> new_names;
  for (size_t k = 0; k < shape.size(); ++k) {
    const int64_t found = array.shape(static_cast<py::ssize_t>(k));
    int64_t want = shape[k].size;
    if (!shape[k].name.empty()) {
      want = Size(shape[k].name);
      auto it = new_names.find(shape[k].name);
      if (want < 0 && it != new_names.end()) want = it->second;
      if (want < 0) {
        new_names[shape[k].name] = found;
        continue;
      }
    }
    if (found != want) {
      throw py::value_error(
          fmt::format("{}: shape {} found, expected {}", arg, ShapeString(array), Describe(shape)));
    }
  }
  for (const auto& [name, size] : new_names) sizes_[name] = size;
  return array;
}

void RequireReal(const py::array& array, const char* arg) {
  const auto itemsize = array.dtype().itemsize();
  if (Kind(array) != 'f' || (itemsize != 4 && itemsize != 8)) {
    throw py::type_error(
        fmt::format("{}: dtype {} found, expected float32 or float64", arg, DtypeName(array)));
  }
}

bool IsDouble(const py::array& array) { return array.dtype().itemsize() == 8; }

py::array_t<uint8_t, py::array::c_style> ReadFlags(const py::array& array, const char* arg) {
  const char kind = Kind(array);
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f') {
    throw py::type_error(fmt::format(
        "{}: dtype {} found, expected bool, an integer or a floating type", arg, DtypeName(array)));
  }
  // numpy's bool is one byte holding 0 or 1: a C-contiguous bool array is read in place, through
  // a uint8 view of its memory (no numpy call).
  if (kind == 'b' && (array.flags() & py::array::c_style)) {
    const std::vector<py::ssize_t> shape(array.shape(), array.shape() + array.ndim());
    return py::array_t<uint8_t, py::array::c_style>(
        shape, static_cast<const uint8_t*>(array.data()), array);
  }
  py::array as_bool = kind == 'b' ? array : py::array(Numpy().attr("not_equal")(array, 0));
  py::array contiguous = Numpy().attr("ascontiguousarray")(as_bool);
  return py::array_t<uint8_t, py::array::c_style>::ensure(contiguous.attr("view")("uint8"));
}

std::vector<int32_t> ReadFrameIndices(const py::array& array, const char* arg, int64_t num_frames) {
  const char kind = Kind(array);
  if (kind != 'i' && kind != 'u' && kind != 'f') {
    throw py::type_error(fmt::format(
        "{}: dtype {} found, expected an integer or a floating type", arg, DtypeName(array)));
  }
  const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  std::vector<int32_t> out(static_cast<size_t>(values.size()));
  const double* data = values.data();
  for (size_t k = 0; k < out.size(); ++k) {
    const double q = std::round(data[k]);
    if (!(q >= 0 && q < static_cast<double>(num_frames))) {
      throw py::value_error(fmt::format(
          "{}: frame index {} (entry {}) outside [0, {})", arg, data[k], k, num_frames));
    }
    out[k] = static_cast<int32_t>(q);
  }
  return out;
}

py::array Transposed(const py::array& array, const std::vector<int>& axes) {
  bool identity = true;
  for (size_t k = 0; k < axes.size(); ++k) identity = identity && axes[k] == static_cast<int>(k);
  if (identity) return array;
  return Numpy().attr("transpose")(array, py::cast(axes));
}

py::array_t<double> ToArray(const std::vector<double>& values,
                            const std::vector<py::ssize_t>& shape) {
  py::array_t<double> out(shape);
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

void RunReleased(int threads, const std::function<void()>& fn) {
  if (threads < 0) throw py::value_error(fmt::format("threads: {} found, expected >= 0", threads));
  // More threads than TBB's workers cannot run (an arena of a million slots crashed the
  // interpreter): clamp to the cores.
  threads = std::min(threads, tbb::info::default_concurrency());
  py::gil_scoped_release release;
  if (threads == 0) {
    fn();
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute(fn);
}

}  // namespace lt3d::python
