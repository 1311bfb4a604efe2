// NumPy .npy arrays: parsing, serialising, reading and writing. Header versions 1.0, 2.0 and
// 3.0; dtypes b1, i1..i8, u1..u8, f2, f4, f8 in either byte order, and fixed-width bytes |S<n>;
// C or Fortran order.
//
// Conventions: after parsing, NpyArray::data holds the elements in the file's element order
// (Fortran order stays Fortran order) but always in native little-endian byte order, so a
// big-endian '>f4' file reads like a '<f4' one. Every To*() accessor returns elements in C
// (row-major) order whatever the file's order. Writers always produce the oldest header version
// that fits the header (1.0 in practice), little-endian, with the same element order as the array.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lt3d {

enum class DType {
  kBool,
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUInt8,
  kUInt16,
  kUInt32,
  kUInt64,
  kFloat16,
  kFloat32,
  kFloat64,
  kBytes,  // numpy '|S<n>': fixed-width byte strings, item_size = n
};

// True for every dtype except kBytes.
bool IsNumeric(DType dtype);

// Exact IEEE 754 binary16 -> binary32 conversion (subnormals, infinities and NaN payloads kept).
float HalfToFloat(uint16_t half);
// binary32 -> binary16 with round-to-nearest-even; overflow gives infinity, NaN stays NaN.
uint16_t FloatToHalf(float value);

struct NpyArray {
  DType dtype = DType::kFloat32;
  size_t item_size = 4;       // bytes per element (n for |S<n>)
  std::vector<size_t> shape;  // empty for a 0-d (scalar) array
  bool fortran_order = false;
  std::vector<uint8_t> data;  // NumElements() * item_size bytes, native little-endian

  // Product of shape (1 for a 0-d array).
  size_t NumElements() const;

  // Element values converted to the requested type, in C order. Numeric dtypes only: calling
  // one on a kBytes array throws FormatError. ToInt64 truncates floats toward zero and throws
  // FormatError for a NaN, an infinity or a uint64 / float beyond the int64 range.
  std::vector<double> ToDouble() const;
  std::vector<float> ToFloat() const;
  std::vector<int64_t> ToInt64() const;
  // 1 where the element is non-zero (NaN counts as non-zero, as in numpy), else 0.
  std::vector<uint8_t> ToBool() const;

  // Entry i (C order) of a kBytes array with trailing zero bytes removed, as numpy does.
  std::string BytesAt(size_t i) const;

  // "(40, 256, 5)", "(7,)" or "()" as numpy prints shapes.
  std::string DescribeShape() const;
  // The numpy descr of this array as written: "<f4", "|u1", "|b1", "|S12", ...
  std::string DTypeName() const;

  // The same elements laid out in C order (a copy; returns *this if already C order).
  NpyArray ToCOrder() const;

  // Factories: C-order arrays of the given shape whose elements are copied from `values`
  // (NumElements(shape) values are read).
  static NpyArray FromFloat(std::vector<size_t> shape, const float* values);
  static NpyArray FromDouble(std::vector<size_t> shape, const double* values);
  // Stores float16 (numpy '<f2'), rounding each value to the nearest half.
  static NpyArray FromFloatAsHalf(std::vector<size_t> shape, const float* values);
  static NpyArray FromUInt8(std::vector<size_t> shape, const uint8_t* values);
  static NpyArray FromUInt16(std::vector<size_t> shape, const uint16_t* values);
  static NpyArray FromInt32(std::vector<size_t> shape, const int32_t* values);
  static NpyArray FromInt64(std::vector<size_t> shape, const int64_t* values);
  // Non-zero values become true.
  static NpyArray FromBool(std::vector<size_t> shape, const uint8_t* values);
  // A 1-d |S<n> array, n = longest entry (at least 1); shorter entries are zero-padded.
  static NpyArray FromBytes(const std::vector<std::string>& entries);
};

// Shape pattern for input checks: one entry per axis, -1 = any length. {-1, -1, 2} matches
// (S, N, 2) for any S, N.
using ShapePattern = std::vector<int64_t>;
// "(*, *, 2)" for {-1, -1, 2}.
std::string DescribeShapePattern(const ShapePattern& pattern);
bool ShapeMatches(const NpyArray& array, const ShapePattern& pattern);
// Throws FormatError "<what>: shape (3, 4) (expected (*, *, 2))" unless the shape matches.
// `what` names the source, e.g. "anno.npz: key 'trajs_2d'".
void ExpectShape(const NpyArray& array, const ShapePattern& pattern, const std::string& what);
// Throws FormatError "<what>: dtype |S5 (expected a numeric dtype)" for a kBytes array.
void ExpectNumeric(const NpyArray& array, const std::string& what);

// Parses the bytes of a .npy file. Throws FormatError whose message starts with
// `name_for_errors` for a bad magic, unsupported version or dtype, malformed header or
// data whose length differs from shape * item_size.
NpyArray ParseNpy(const std::string& bytes, const std::string& name_for_errors);
// The bytes of a .npy file holding `array` (little-endian, header version 1.0 unless the
// header needs 2.0).
std::string SerializeNpy(const NpyArray& array);

// Reads a .npy file (IoError when it cannot be read, FormatError when malformed).
NpyArray ReadNpy(const std::filesystem::path& path);
// Writes a .npy file atomically.
void WriteNpy(const std::filesystem::path& path, const NpyArray& array);

}  // namespace lt3d
