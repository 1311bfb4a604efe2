// Fuzzes ParseNpy and every accessor of the parsed array (the accessors convert dtypes and
// reorder Fortran data, so they see whatever shape and item size the header claimed).
#include <cstdint>
#include <string>

#include "core/npy.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] {
    const lt3d::NpyArray array = lt3d::ParseNpy(bytes, "fuzz.npy");
    array.DescribeShape();
    array.DTypeName();
    array.ToCOrder();
    if (array.dtype == lt3d::DType::kBytes) {
      if (array.NumElements() > 0) array.BytesAt(array.NumElements() - 1);
      return;
    }
    array.ToDouble();
    array.ToFloat();
    array.ToBool();
    array.ToInt64();
  });
  return 0;
}
