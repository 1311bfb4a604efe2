#include "core/npy.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace lt3d {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "NpyArray::data is little-endian = native");

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;

uint32_t FloatBits(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

float BitsToFloat(uint32_t bits) {
  float value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

// Product of `shape`, or nullopt when it overflows size_t.
std::optional<size_t> CheckedProduct(const std::vector<size_t>& shape) {
  size_t n = 1;
  for (size_t d : shape) {
    if (d != 0 && n > std::numeric_limits<size_t>::max() / d) return std::nullopt;
    n *= d;
  }
  return n;
}

size_t ProductOrDie(const std::vector<size_t>& shape) {
  auto n = CheckedProduct(shape);
  LT3D_ASSERT_MSG(n.has_value(), "shape product overflows");
  return *n;
}

// ---- Header dict parser. The header is a Python dict literal such as
// {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), } with arbitrary spacing.

struct HeaderValue {
  enum Kind { kString, kBool, kTuple } kind;
  std::string text;
  bool flag = false;
  std::vector<size_t> items;
};

class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& name) : text_(text), name_(name) {}

  // Parses the whole dict; each key appears at most once.
  std::vector<std::pair<std::string, HeaderValue>> ParseDict() {
    std::vector<std::pair<std::string, HeaderValue>> entries;
    SkipSpace();
    Expect('{', "'{' opening the header dict");
    SkipSpace();
    while (Peek() != '}') {
      std::string key = ParseString("a quoted key");
      for (const auto& entry : entries) {
        if (entry.first == key) Fail(fmt::format("key '{}' appears twice", key));
      }
      SkipSpace();
      Expect(':', fmt::format("':' after key '{}'", key));
      SkipSpace();
      entries.emplace_back(key, ParseValue(key));
      SkipSpace();
      if (Peek() == ',') {
        ++pos_;
        SkipSpace();
      } else if (Peek() != '}') {
        Fail("expected ',' or '}' after a value");
      }
    }
    ++pos_;
    SkipSpace();
    if (pos_ != text_.size()) Fail("unexpected text after the closing '}'");
    return entries;
  }

 private:
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  [[noreturn]] void Fail(const std::string& what) const {
    throw FormatError(fmt::format("{}: malformed npy header at offset {}: {}", name_, pos_, what));
  }

  void SkipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r')) {
      ++pos_;
    }
  }

  void Expect(char c, const std::string& what) {
    if (Peek() != c) Fail(fmt::format("expected {}", what));
    ++pos_;
  }

  std::string ParseString(const std::string& what) {
    char quote = Peek();
    if (quote != '\'' && quote != '"') Fail(fmt::format("expected {}", what));
    ++pos_;
    size_t end = text_.find(quote, pos_);
    if (end == std::string::npos) Fail("unterminated string");
    std::string s = text_.substr(pos_, end - pos_);
    // Escapes never occur in the keys and dtype strings numpy writes; refusing them keeps the
    // parser simple and exact.
    if (s.find('\\') != std::string::npos) Fail("escape sequences are not supported");
    pos_ = end + 1;
    return s;
  }

  bool StartsWith(const char* word) const {
    return text_.compare(pos_, std::strlen(word), word) == 0;
  }

  size_t ParseSize() {
    if (Peek() < '0' || Peek() > '9') Fail("expected a non-negative integer in the shape tuple");
    size_t value = 0;
    while (Peek() >= '0' && Peek() <= '9') {
      size_t digit = static_cast<size_t>(Peek() - '0');
      if (value > (std::numeric_limits<size_t>::max() - digit) / 10) Fail("shape entry too large");
      value = value * 10 + digit;
      ++pos_;
    }
    // Python 2 numpy wrote long integers with an 'L' suffix, e.g. (3L, 4L).
    if (Peek() == 'L') ++pos_;
    return value;
  }

  HeaderValue ParseValue(const std::string& key) {
    HeaderValue value;
    char c = Peek();
    if (c == '\'' || c == '"') {
      value.kind = HeaderValue::kString;
      value.text = ParseString("a string");
    } else if (StartsWith("True")) {
      value.kind = HeaderValue::kBool;
      value.flag = true;
      pos_ += 4;
    } else if (StartsWith("False")) {
      value.kind = HeaderValue::kBool;
      value.flag = false;
      pos_ += 5;
    } else if (c == '(') {
      value.kind = HeaderValue::kTuple;
      ++pos_;
      SkipSpace();
      bool saw_comma = false;
      while (Peek() != ')') {
        value.items.push_back(ParseSize());
        SkipSpace();
        if (Peek() == ',') {
          saw_comma = true;
          ++pos_;
          SkipSpace();
        } else if (Peek() != ')') {
          Fail("expected ',' or ')' in the shape tuple");
        }
      }
      // "(3)" is the integer 3 in Python, not a tuple.
      if (value.items.size() == 1 && !saw_comma)
        Fail("expected a tuple, found a parenthesised integer");
      ++pos_;
    } else if (c == '[') {
      Fail(fmt::format("value of '{}' is a list (structured dtypes are not supported)", key));
    } else {
      Fail(fmt::format("unsupported value for key '{}'", key));
    }
    return value;
  }

  const std::string& text_;
  const std::string& name_;
  size_t pos_ = 0;
};

// Maps a numpy descr to dtype and item size, or throws.
void ParseDescr(const std::string& descr,
                const std::string& name,
                NpyArray* array,
                bool* big_endian) {
  auto fail = [&]() -> void {
    throw FormatError(
        fmt::format("{}: unsupported dtype '{}' (expected b1, i1..i8, u1..u8, f2, f4, f8 or |S<n>, "
                    "any byte order)",
                    name,
                    descr));
  };
  if (descr.size() < 2) fail();
  char order = descr[0];
  if (order != '<' && order != '>' && order != '|' && order != '=') fail();
  *big_endian = order == '>';
  char kind = descr[1];
  std::string digits = descr.substr(2);
  if (digits.empty() || digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    fail();
  }
  size_t size = std::stoul(digits);
  array->item_size = size;
  switch (kind) {
    case 'b':
      if (size != 1) fail();
      array->dtype = DType::kBool;
      return;
    case 'i':
    case 'u': {
      bool is_signed = kind == 'i';
      if (size == 1) {
        array->dtype = is_signed ? DType::kInt8 : DType::kUInt8;
      } else if (size == 2) {
        array->dtype = is_signed ? DType::kInt16 : DType::kUInt16;
      } else if (size == 4) {
        array->dtype = is_signed ? DType::kInt32 : DType::kUInt32;
      } else if (size == 8) {
        array->dtype = is_signed ? DType::kInt64 : DType::kUInt64;
      } else {
        fail();
      }
      return;
    }
    case 'f':
      if (size == 2) {
        array->dtype = DType::kFloat16;
      } else if (size == 4) {
        array->dtype = DType::kFloat32;
      } else if (size == 8) {
        array->dtype = DType::kFloat64;
      } else {
        fail();
      }
      return;
    case 'S':
      if (size == 0) fail();
      array->dtype = DType::kBytes;
      return;
    default:
      fail();
  }
}

uint32_t ReadLe(const std::string& bytes, size_t pos, size_t count) {
  uint32_t value = 0;
  for (size_t i = 0; i < count; ++i) {
    value |= static_cast<uint32_t>(static_cast<uint8_t>(bytes[pos + i])) << (8 * i);
  }
  return value;
}

// Unaligned load of one T.
template <typename T>
T Load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

// Calls fn(value) for each element in C order, `value` being the element in its own C++ type
// (uint16_t bit pattern decoded to float for float16).
template <typename Fn>
void ForEachElement(const NpyArray& array, Fn&& fn) {
  LT3D_CHECK_INPUT(IsNumeric(array.dtype),
                   FormatError,
                   "npy array of dtype {}: expected a numeric dtype",
                   array.DTypeName());
  const NpyArray* src = &array;
  NpyArray c_order;
  if (array.fortran_order && array.shape.size() > 1) {
    c_order = array.ToCOrder();
    src = &c_order;
  }
  size_t n = src->NumElements();
  LT3D_ASSERT(src->data.size() == n * src->item_size);
  const uint8_t* p = src->data.data();
  for (size_t i = 0; i < n; ++i, p += src->item_size) {
    switch (src->dtype) {
      case DType::kBool:
        fn(static_cast<uint8_t>(*p != 0), i);
        break;
      case DType::kInt8:
        // Widened so that no generic code handles a (signed) char.
        fn(static_cast<int32_t>(Load<int8_t>(p)), i);
        break;
      case DType::kInt16:
        fn(Load<int16_t>(p), i);
        break;
      case DType::kInt32:
        fn(Load<int32_t>(p), i);
        break;
      case DType::kInt64:
        fn(Load<int64_t>(p), i);
        break;
      case DType::kUInt8:
        fn(Load<uint8_t>(p), i);
        break;
      case DType::kUInt16:
        fn(Load<uint16_t>(p), i);
        break;
      case DType::kUInt32:
        fn(Load<uint32_t>(p), i);
        break;
      case DType::kUInt64:
        fn(Load<uint64_t>(p), i);
        break;
      case DType::kFloat16:
        fn(HalfToFloat(Load<uint16_t>(p)), i);
        break;
      case DType::kFloat32:
        fn(Load<float>(p), i);
        break;
      case DType::kFloat64:
        fn(Load<double>(p), i);
        break;
      case DType::kBytes:
        LT3D_ASSERT(false);
    }
  }
}

template <typename T>
NpyArray FromValues(DType dtype, std::vector<size_t> shape, const T* values) {
  NpyArray array;
  array.dtype = dtype;
  array.item_size = sizeof(T);
  array.shape = std::move(shape);
  size_t n = ProductOrDie(array.shape);
  LT3D_ASSERT(n == 0 || values != nullptr);
  array.data.resize(n * sizeof(T));
  if (n > 0) std::memcpy(array.data.data(), values, n * sizeof(T));
  return array;
}

}  // namespace

bool IsNumeric(DType dtype) { return dtype != DType::kBytes; }

float HalfToFloat(uint16_t half) {
  uint32_t sign = static_cast<uint32_t>(half & 0x8000u) << 16;
  uint32_t exponent = (half >> 10) & 0x1Fu;
  uint32_t mantissa = half & 0x3FFu;
  if (exponent == 0) {
    // Zero or subnormal: mantissa * 2^-24, which float32 represents exactly.
    float magnitude = std::ldexp(static_cast<float>(mantissa), -24);
    return BitsToFloat(sign | FloatBits(magnitude));
  }
  if (exponent == 31) return BitsToFloat(sign | 0x7F800000u | (mantissa << 13));
  return BitsToFloat(sign | ((exponent + 112) << 23) | (mantissa << 13));
}

uint16_t FloatToHalf(float value) {
  uint32_t bits = FloatBits(value);
  uint16_t sign = static_cast<uint16_t>((bits >> 16) & 0x8000u);
  uint32_t magnitude = bits & 0x7FFFFFFFu;
  if (magnitude > 0x7F800000u) {
    // NaN: keep the top payload bits and force the quiet bit so the result stays a NaN.
    return static_cast<uint16_t>(sign | 0x7E00u | ((magnitude >> 13) & 0x3FFu));
  }
  if (magnitude == 0x7F800000u) return static_cast<uint16_t>(sign | 0x7C00u);
  int exponent = static_cast<int>(magnitude >> 23) - 127 + 15;
  if (exponent >= 31) return static_cast<uint16_t>(sign | 0x7C00u);
  if (exponent <= 0) {
    if (exponent < -10) return sign;
    uint32_t mantissa = (magnitude & 0x7FFFFFu) | 0x800000u;
    uint32_t shift = static_cast<uint32_t>(14 - exponent);
    uint32_t result = mantissa >> shift;
    uint32_t remainder = mantissa & ((1u << shift) - 1);
    uint32_t halfway = 1u << (shift - 1);
    if (remainder > halfway || (remainder == halfway && (result & 1u))) ++result;
    return static_cast<uint16_t>(sign | result);
  }
  uint32_t result = (static_cast<uint32_t>(exponent) << 10) | ((magnitude >> 13) & 0x3FFu);
  uint32_t remainder = magnitude & 0x1FFFu;
  // A carry out of the mantissa correctly bumps the exponent (up to infinity).
  if (remainder > 0x1000u || (remainder == 0x1000u && (result & 1u))) ++result;
  return static_cast<uint16_t>(sign | result);
}

size_t NpyArray::NumElements() const { return ProductOrDie(shape); }

NpyArray NpyArray::ToCOrder() const {
  if (!fortran_order) return *this;
  NpyArray out = *this;
  out.fortran_order = false;
  if (shape.size() <= 1) return out;
  size_t n = NumElements();
  LT3D_ASSERT(data.size() == n * item_size);
  if (n == 0) return out;
  // Walk C order with an odometer over the index, tracking the Fortran storage offset.
  size_t ndim = shape.size();
  std::vector<size_t> fortran_stride(ndim);
  size_t stride = 1;
  for (size_t d = 0; d < ndim; ++d) {
    fortran_stride[d] = stride;
    stride *= shape[d];
  }
  std::vector<size_t> index(ndim, 0);
  size_t offset = 0;
  for (size_t i = 0; i < n; ++i) {
    std::memcpy(out.data.data() + i * item_size, data.data() + offset * item_size, item_size);
    for (size_t d = ndim; d-- > 0;) {
      if (++index[d] < shape[d]) {
        offset += fortran_stride[d];
        break;
      }
      offset -= (shape[d] - 1) * fortran_stride[d];
      index[d] = 0;
    }
  }
  return out;
}

std::vector<double> NpyArray::ToDouble() const {
  std::vector<double> out(NumElements());
  ForEachElement(*this, [&](auto v, size_t i) { out[i] = static_cast<double>(v); });
  return out;
}

std::vector<float> NpyArray::ToFloat() const {
  std::vector<float> out(NumElements());
  ForEachElement(*this, [&](auto v, size_t i) { out[i] = static_cast<float>(v); });
  return out;
}

std::vector<int64_t> NpyArray::ToInt64() const {
  std::vector<int64_t> out(NumElements());
  ForEachElement(*this, [&](auto v, size_t i) {
    using T = decltype(v);
    if constexpr (std::is_floating_point_v<T>) {
      // 2^63 is exactly representable; anything at or beyond it does not fit.
      constexpr double kLimit = 9223372036854775808.0;
      double d = static_cast<double>(v);
      LT3D_CHECK_INPUT(std::isfinite(d) && d >= -kLimit && d < kLimit,
                       FormatError,
                       "npy array of dtype {}: element {} is {} (expected a finite value within "
                       "the int64 range)",
                       DTypeName(),
                       i,
                       d);
      out[i] = static_cast<int64_t>(d);
    } else if constexpr (std::is_same_v<T, uint64_t>) {
      LT3D_CHECK_INPUT(
          v <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max()),
          FormatError,
          "npy array of dtype {}: element {} is {} (expected a value within the int64 range)",
          DTypeName(),
          i,
          v);
      out[i] = static_cast<int64_t>(v);
    } else {
      out[i] = static_cast<int64_t>(v);
    }
  });
  return out;
}

std::vector<uint8_t> NpyArray::ToBool() const {
  std::vector<uint8_t> out(NumElements());
  // NaN != 0 is true, matching numpy's bool(nan).
  ForEachElement(*this, [&](auto v, size_t i) { out[i] = v != 0 ? 1 : 0; });
  return out;
}

std::string NpyArray::BytesAt(size_t i) const {
  LT3D_CHECK_INPUT(dtype == DType::kBytes,
                   InvalidArgument,
                   "npy array of dtype {}: BytesAt needs a |S<n> array",
                   DTypeName());
  size_t n = NumElements();
  LT3D_CHECK_INPUT(
      i < n, InvalidArgument, "npy array of shape {}: index {} out of range", DescribeShape(), i);
  LT3D_ASSERT(data.size() == n * item_size);
  size_t storage = i;
  if (fortran_order && shape.size() > 1) {
    // Convert the C-order index to a Fortran storage index.
    size_t rest = i;
    size_t stride = 1;
    std::vector<size_t> fortran_stride(shape.size());
    for (size_t d = 0; d < shape.size(); ++d) {
      fortran_stride[d] = stride;
      stride *= shape[d];
    }
    storage = 0;
    for (size_t d = shape.size(); d-- > 0;) {
      storage += (rest % shape[d]) * fortran_stride[d];
      rest /= shape[d];
    }
  }
  const char* begin = reinterpret_cast<const char*>(data.data()) + storage * item_size;
  size_t length = item_size;
  while (length > 0 && begin[length - 1] == '\0') --length;
  return std::string(begin, length);
}

std::string NpyArray::DescribeShape() const {
  std::string s = "(";
  for (size_t d = 0; d < shape.size(); ++d) {
    if (d > 0) s += ", ";
    s += std::to_string(shape[d]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

std::string NpyArray::DTypeName() const {
  switch (dtype) {
    case DType::kBool:
      return "|b1";
    case DType::kInt8:
      return "|i1";
    case DType::kInt16:
      return "<i2";
    case DType::kInt32:
      return "<i4";
    case DType::kInt64:
      return "<i8";
    case DType::kUInt8:
      return "|u1";
    case DType::kUInt16:
      return "<u2";
    case DType::kUInt32:
      return "<u4";
    case DType::kUInt64:
      return "<u8";
    case DType::kFloat16:
      return "<f2";
    case DType::kFloat32:
      return "<f4";
    case DType::kFloat64:
      return "<f8";
    case DType::kBytes:
      return fmt::format("|S{}", item_size);
  }
  return "?";
}

NpyArray NpyArray::FromFloat(std::vector<size_t> shape, const float* values) {
  return FromValues(DType::kFloat32, std::move(shape), values);
}

NpyArray NpyArray::FromDouble(std::vector<size_t> shape, const double* values) {
  return FromValues(DType::kFloat64, std::move(shape), values);
}

NpyArray NpyArray::FromFloatAsHalf(std::vector<size_t> shape, const float* values) {
  size_t n = ProductOrDie(shape);
  LT3D_ASSERT(n == 0 || values != nullptr);
  std::vector<uint16_t> halves(n);
  for (size_t i = 0; i < n; ++i) halves[i] = FloatToHalf(values[i]);
  return FromValues(DType::kFloat16, std::move(shape), halves.data());
}

NpyArray NpyArray::FromUInt8(std::vector<size_t> shape, const uint8_t* values) {
  return FromValues(DType::kUInt8, std::move(shape), values);
}

NpyArray NpyArray::FromUInt16(std::vector<size_t> shape, const uint16_t* values) {
  return FromValues(DType::kUInt16, std::move(shape), values);
}

NpyArray NpyArray::FromInt32(std::vector<size_t> shape, const int32_t* values) {
  return FromValues(DType::kInt32, std::move(shape), values);
}

NpyArray NpyArray::FromInt64(std::vector<size_t> shape, const int64_t* values) {
  return FromValues(DType::kInt64, std::move(shape), values);
}

NpyArray NpyArray::FromBool(std::vector<size_t> shape, const uint8_t* values) {
  NpyArray array = FromValues(DType::kBool, std::move(shape), values);
  for (uint8_t& b : array.data) b = b != 0 ? 1 : 0;
  return array;
}

NpyArray NpyArray::FromBytes(const std::vector<std::string>& entries) {
  size_t width = 1;
  for (const auto& e : entries) width = std::max(width, e.size());
  NpyArray array;
  array.dtype = DType::kBytes;
  array.item_size = width;
  array.shape = {entries.size()};
  array.data.assign(entries.size() * width, 0);
  for (size_t i = 0; i < entries.size(); ++i) {
    std::memcpy(array.data.data() + i * width, entries[i].data(), entries[i].size());
  }
  return array;
}

std::string DescribeShapePattern(const ShapePattern& pattern) {
  std::string s = "(";
  for (size_t d = 0; d < pattern.size(); ++d) {
    if (d > 0) s += ", ";
    s += pattern[d] < 0 ? std::string("*") : std::to_string(pattern[d]);
  }
  if (pattern.size() == 1) s += ",";
  return s + ")";
}

bool ShapeMatches(const NpyArray& array, const ShapePattern& pattern) {
  if (array.shape.size() != pattern.size()) return false;
  for (size_t d = 0; d < pattern.size(); ++d) {
    if (pattern[d] >= 0 && array.shape[d] != static_cast<size_t>(pattern[d])) return false;
  }
  return true;
}

void ExpectShape(const NpyArray& array, const ShapePattern& pattern, const std::string& what) {
  LT3D_CHECK_INPUT(ShapeMatches(array, pattern),
                   FormatError,
                   "{}: shape {} (expected {})",
                   what,
                   array.DescribeShape(),
                   DescribeShapePattern(pattern));
}

void ExpectNumeric(const NpyArray& array, const std::string& what) {
  LT3D_CHECK_INPUT(IsNumeric(array.dtype),
                   FormatError,
                   "{}: dtype {} (expected a numeric dtype)",
                   what,
                   array.DTypeName());
}

NpyArray ParseNpy(const std::string& bytes, const std::string& name) {
  LT3D_CHECK_INPUT(
      bytes.size() >= kMagicSize + 2 && bytes.compare(0, kMagicSize, kMagic, kMagicSize) == 0,
      FormatError,
      "{}: not an npy file (expected the magic \\x93NUMPY)",
      name);
  int major = static_cast<uint8_t>(bytes[6]);
  int minor = static_cast<uint8_t>(bytes[7]);
  LT3D_CHECK_INPUT((major == 1 || major == 2 || major == 3) && minor == 0,
                   FormatError,
                   "{}: npy format version {}.{} (expected 1.0, 2.0 or 3.0)",
                   name,
                   major,
                   minor);
  size_t length_bytes = major == 1 ? 2 : 4;
  size_t preamble = kMagicSize + 2 + length_bytes;
  LT3D_CHECK_INPUT(bytes.size() >= preamble, FormatError, "{}: truncated npy preamble", name);
  size_t header_len = ReadLe(bytes, kMagicSize + 2, length_bytes);
  LT3D_CHECK_INPUT(header_len <= bytes.size() - preamble,
                   FormatError,
                   "{}: npy header of {} bytes runs past the end of the file ({} bytes)",
                   name,
                   header_len,
                   bytes.size());
  std::string header = bytes.substr(preamble, header_len);
  // Version 1.0 and 2.0 headers are latin-1, 3.0 UTF-8; the keys and values we accept are
  // ASCII, so any other byte is an error caught by the parser.
  auto entries = HeaderParser(header, name).ParseDict();

  const HeaderValue* descr = nullptr;
  const HeaderValue* fortran = nullptr;
  const HeaderValue* shape = nullptr;
  for (const auto& [key, value] : entries) {
    if (key == "descr") {
      descr = &value;
    } else if (key == "fortran_order") {
      fortran = &value;
    } else if (key == "shape") {
      shape = &value;
    } else {
      throw FormatError(
          fmt::format("{}: npy header has unexpected key '{}' (expected only 'descr', "
                      "'fortran_order', 'shape')",
                      name,
                      key));
    }
  }
  LT3D_CHECK_INPUT(
      descr, FormatError, "{}: npy header lacks 'descr' (expected a dtype string)", name);
  LT3D_CHECK_INPUT(
      fortran, FormatError, "{}: npy header lacks 'fortran_order' (expected True or False)", name);
  LT3D_CHECK_INPUT(shape, FormatError, "{}: npy header lacks 'shape' (expected a tuple)", name);
  LT3D_CHECK_INPUT(descr->kind == HeaderValue::kString,
                   FormatError,
                   "{}: npy header 'descr' is not a string (expected a dtype string such as '<f4')",
                   name);
  LT3D_CHECK_INPUT(fortran->kind == HeaderValue::kBool,
                   FormatError,
                   "{}: npy header 'fortran_order' is not a boolean (expected True or False)",
                   name);
  LT3D_CHECK_INPUT(shape->kind == HeaderValue::kTuple,
                   FormatError,
                   "{}: npy header 'shape' is not a tuple (expected a tuple of integers)",
                   name);

  NpyArray array;
  bool big_endian = false;
  ParseDescr(descr->text, name, &array, &big_endian);
  array.fortran_order = fortran->flag;
  array.shape = shape->items;

  auto count = CheckedProduct(array.shape);
  LT3D_CHECK_INPUT(count && *count <= std::numeric_limits<size_t>::max() / array.item_size,
                   FormatError,
                   "{}: npy shape {} is too large",
                   name,
                   array.DescribeShape());
  size_t expected = *count * array.item_size;
  size_t data_offset = preamble + header_len;
  size_t available = bytes.size() - data_offset;
  LT3D_CHECK_INPUT(available >= expected,
                   FormatError,
                   "{}: truncated npy data: shape {} of {} needs {} bytes, file has {}",
                   name,
                   array.DescribeShape(),
                   descr->text,
                   expected,
                   available);
  LT3D_CHECK_INPUT(
      available == expected,
      FormatError,
      "{}: npy data has {} bytes after the array (expected {} bytes for shape {} of {})",
      name,
      available - expected,
      expected,
      array.DescribeShape(),
      descr->text);
  array.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(data_offset), bytes.end());
  if (big_endian && array.dtype != DType::kBytes && array.item_size > 1) {
    for (size_t i = 0; i < array.data.size(); i += array.item_size) {
      std::reverse(array.data.begin() + static_cast<std::ptrdiff_t>(i),
                   array.data.begin() + static_cast<std::ptrdiff_t>(i + array.item_size));
    }
  }
  return array;
}

std::string SerializeNpy(const NpyArray& array) {
  LT3D_ASSERT_MSG(array.data.size() == array.NumElements() * array.item_size,
                  "npy array data size {} does not match shape {} of {}",
                  array.data.size(),
                  array.DescribeShape(),
                  array.DTypeName());
  std::string dict = fmt::format("{{'descr': '{}', 'fortran_order': {}, 'shape': {}, }}",
                                 array.DTypeName(),
                                 array.fortran_order ? "True" : "False",
                                 array.DescribeShape());
  // numpy pads the header with spaces and a final newline so the data start 64-byte aligned.
  size_t preamble = kMagicSize + 2 + 2;
  int major = 1;
  size_t total = preamble + dict.size() + 1;
  size_t padded = (total + 63) / 64 * 64;
  if (padded - preamble > 0xFFFF) {
    major = 2;
    preamble = kMagicSize + 2 + 4;
    total = preamble + dict.size() + 1;
    padded = (total + 63) / 64 * 64;
  }
  size_t header_len = padded - preamble;
  std::string out(kMagic, kMagicSize);
  out += static_cast<char>(major);
  out += '\0';
  for (size_t i = 0; i < (major == 1 ? 2u : 4u); ++i)
    out += static_cast<char>((header_len >> (8 * i)) & 0xFF);
  out += dict;
  out.append(padded - total, ' ');
  out += '\n';
  out.append(reinterpret_cast<const char*>(array.data.data()), array.data.size());
  return out;
}

NpyArray ReadNpy(const std::filesystem::path& path) {
  return ParseNpy(ReadFileBytes(path), path.string());
}

void WriteNpy(const std::filesystem::path& path, const NpyArray& array) {
  WriteFileAtomic(path, SerializeNpy(array));
}

}  // namespace lt3d
