// Fuzzes the readers of lt3d HDF5 prediction files (ReadPredictionHdf5, ReadTrackSetHdf5,
// ReadHdf5Header, IsLt3dHdf5 and lt3d info's DescribeFile) on files that libhdf5 writes from
// the fuzzer's choices: which root attributes and /tracks datasets exist, their types (integers
// of both byte orders, floats, fixed and variable-length strings, enums, compounds), dataspaces,
// chunking and values; then damage to the global heap collection holding the variable-length
// strings, the part of the file format lt3d's read driver guards (core/hdf5_read_driver.h).
//
// The rest of the file's metadata stays as libhdf5 wrote it: libhdf5 1.10 decodes object headers
// without bounds checks, so mutating raw file bytes finds crashes inside libhdf5 within seconds
// that no caller can prevent (fuzz/findings/README.md). This target fuzzes what lt3d decides on
// top of libhdf5. Every choice defaults to the valid layout, so the empty input is a valid file.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/file_info.h"
#include "core/hdf5_io.h"
#include "fuzz/fuzz_util.h"

namespace {

// The element types a dataset or attribute may be written with; kDefault stands for the
// schema's type of the dataset or attribute.
enum class Kind {
  kDefault,
  kU8,
  kI16Be,
  kI32,
  kI64,
  kF32,
  kF32Be,
  kF64,
  kBoolEnum,
  kVarString,
  kFixedString,
  kCompound,
  kCount
};

hid_t CreateType(Kind kind, Kind schema_kind, FuzzedDataProvider& in) {
  switch (kind == Kind::kDefault ? schema_kind : kind) {
    case Kind::kDefault:
      break;
    case Kind::kU8:
      return H5Tcopy(H5T_STD_U8LE);
    case Kind::kI16Be:
      return H5Tcopy(H5T_STD_I16BE);
    case Kind::kI32:
      return H5Tcopy(H5T_STD_I32LE);
    case Kind::kI64:
      return H5Tcopy(H5T_STD_I64LE);
    case Kind::kF32:
      return H5Tcopy(H5T_IEEE_F32LE);
    case Kind::kF32Be:
      return H5Tcopy(H5T_IEEE_F32BE);
    case Kind::kF64:
      return H5Tcopy(H5T_IEEE_F64LE);
    case Kind::kBoolEnum: {  // what h5py writes for numpy bools
      const hid_t type = H5Tenum_create(H5T_STD_I8LE);
      const int8_t no = 0, yes = 1;
      H5Tenum_insert(type, "FALSE", &no);
      H5Tenum_insert(type, "TRUE", &yes);
      return type;
    }
    case Kind::kVarString: {
      const hid_t type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, H5T_VARIABLE);
      H5Tset_cset(type, H5T_CSET_UTF8);
      return type;
    }
    case Kind::kFixedString: {
      const hid_t type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, in.ConsumeIntegralInRange<size_t>(1, 24));
      H5Tset_strpad(type, in.ConsumeBool() ? H5T_STR_NULLPAD : H5T_STR_NULLTERM);
      return type;
    }
    case Kind::kCompound: {
      const hid_t type = H5Tcreate(H5T_COMPOUND, 8);
      H5Tinsert(type, "a", 0, H5T_IEEE_F32LE);
      H5Tinsert(type, "b", 4, H5T_STD_I32LE);
      return type;
    }
    case Kind::kCount:
      break;
  }
  return -1;
}

Kind PickKind(FuzzedDataProvider& in) {
  // Half of the choices keep the schema's type, so that reading gets past the type checks.
  const int pick = in.ConsumeIntegralInRange<int>(0, 2 * static_cast<int>(Kind::kCount) - 1);
  return pick < static_cast<int>(Kind::kCount)
             ? Kind::kDefault
             : static_cast<Kind>(pick % static_cast<int>(Kind::kCount));
}

// The text of a string value: mostly one the readers look for, else the fuzzer's bytes.
std::string PickText(FuzzedDataProvider& in, const std::string& valid) {
  static const char* const kWords[] = {
      "prediction", "sequence", "sceneflow", "first", "strided", ""};
  const int pick = in.ConsumeIntegralInRange<int>(0, 8);
  if (pick == 0) return valid;
  if (pick <= 6) return kWords[pick - 1];
  return in.ConsumeRandomLengthString(40);
}

// Writes `n` elements of `type` (from the fuzzer's bytes, or `text` for strings) with `write`.
template <typename Write>
void WriteValues(
    hid_t type, size_t n, const std::string& text, FuzzedDataProvider& in, Write&& write) {
  if (H5Tis_variable_str(type) > 0) {
    std::vector<std::string> texts(n, text);
    for (size_t i = 1; i < n; ++i) texts[i] = in.ConsumeRandomLengthString(12);
    std::vector<const char*> pointers;
    for (const std::string& t : texts) pointers.push_back(t.c_str());
    write(pointers.data());
    return;
  }
  std::vector<uint8_t> bytes(n * H5Tget_size(type));
  if (H5Tget_class(type) == H5T_STRING) {
    for (size_t i = 0; i < n; ++i)
      std::memcpy(
          &bytes[i * H5Tget_size(type)], text.data(), std::min(text.size(), H5Tget_size(type)));
  } else {
    const std::vector<uint8_t> fuzzed = in.ConsumeBytes<uint8_t>(bytes.size());
    std::copy(fuzzed.begin(), fuzzed.end(), bytes.begin());
  }
  write(bytes.data());
}

// A scalar attribute by default; sometimes a 2-element or an empty (null) dataspace.
hid_t PickAttributeSpace(FuzzedDataProvider& in, size_t* n) {
  switch (in.ConsumeIntegralInRange<int>(0, 5)) {
    case 4: {
      const hsize_t two = 2;
      *n = 2;
      return H5Screate_simple(1, &two, nullptr);
    }
    case 5:
      *n = 0;
      return H5Screate(H5S_NULL);
    default:
      *n = 1;
      return H5Screate(H5S_SCALAR);
  }
}

void WriteAttribute(hid_t loc,
                    const char* name,
                    Kind schema_kind,
                    const std::string& valid_text,
                    int valid_int,
                    FuzzedDataProvider& in) {
  if (in.ConsumeIntegralInRange<int>(0, 9) == 9) return;  // absent
  const hid_t type = CreateType(PickKind(in), schema_kind, in);
  size_t n = 0;
  const hid_t space = PickAttributeSpace(in, &n);
  const hid_t attr = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (attr >= 0 && n > 0) {
    const std::string text = PickText(in, valid_text);
    if (H5Tget_class(type) == H5T_INTEGER) {
      const long long value = in.ConsumeBool() ? in.ConsumeIntegral<int>() : valid_int;
      const std::vector<long long> values(n, value);
      H5Awrite(attr, H5T_NATIVE_LLONG, values.data());
    } else {
      WriteValues(type, n, text, in, [&](const void* buffer) { H5Awrite(attr, type, buffer); });
    }
  }
  if (attr >= 0) H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

struct DatasetSpec {
  const char* name;
  Kind schema_kind;
  std::vector<int> shape;  // -1 = N, -2 = T
};

void WriteDataset(
    hid_t group, const DatasetSpec& spec, hsize_t n, hsize_t t, FuzzedDataProvider& in) {
  if (in.ConsumeIntegralInRange<int>(0, 11) == 11) return;  // absent
  std::vector<hsize_t> dims;
  if (in.ConsumeIntegralInRange<int>(0, 3) < 3) {
    for (int d : spec.shape) dims.push_back(d == -1 ? n : d == -2 ? t : static_cast<hsize_t>(d));
  } else {
    dims.resize(in.ConsumeIntegralInRange<size_t>(0, 4));
    for (hsize_t& d : dims) d = in.ConsumeIntegralInRange<hsize_t>(0, 5);
  }
  size_t count = 1;
  for (hsize_t d : dims) count *= d;
  const hid_t type = CreateType(PickKind(in), spec.schema_kind, in);
  const hid_t space = dims.empty()
                          ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  const bool all_positive = std::all_of(dims.begin(), dims.end(), [](hsize_t d) { return d > 0; });
  if (!dims.empty() && all_positive && in.ConsumeBool()) {  // chunked like the lt3d writer
    H5Pset_chunk(dcpl, static_cast<int>(dims.size()), dims.data());
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 4);
  }
  const hid_t ds = H5Dcreate2(group, spec.name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (ds >= 0 && count > 0) {
    WriteValues(type, count, "", in, [&](const void* buffer) {
      H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
    });
  }
  if (ds >= 0) H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Tclose(type);
}

void WritePredictionFile(const std::filesystem::path& path, FuzzedDataProvider& in) {
  std::lock_guard<std::recursive_mutex> lock(lt3d::Hdf5Mutex());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) return;
  WriteAttribute(file, "lt3d_schema_version", Kind::kI32, "1", 1, in);
  WriteAttribute(file, "kind", Kind::kVarString, "prediction", 0, in);
  WriteAttribute(file, "source_format", Kind::kVarString, "oracle", 0, in);
  WriteAttribute(file, "name", Kind::kVarString, "video", 0, in);
  WriteAttribute(file, "method", Kind::kVarString, "oracle", 0, in);
  // N and T default to 2 and 3 (the empty input), and range over 0 to 5.
  const hsize_t n = (in.ConsumeIntegralInRange<hsize_t>(0, 5) + 2) % 6;
  const hsize_t t = (in.ConsumeIntegralInRange<hsize_t>(0, 5) + 3) % 6;
  if (in.ConsumeIntegralInRange<int>(0, 15) < 15) {
    const hid_t tracks = H5Gcreate2(file, "tracks", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    WriteAttribute(tracks, "query_mode", Kind::kVarString, "first", 0, in);
    const DatasetSpec specs[] = {
        {"xyz", Kind::kF32, {-1, -2, 3}},
        {"uv", Kind::kF32, {-1, -2, 2}},
        {"occluded", Kind::kU8, {-1, -2}},
        {"valid", Kind::kU8, {-1, -2}},
        {"query_frame", Kind::kI32, {-1}},
        {"query_xyz", Kind::kF32, {-1, 3}},
        {"query_uv", Kind::kF32, {-1, 2}},
        {"occlusion_score", Kind::kF32, {-1, -2}},
    };
    for (const DatasetSpec& spec : specs) WriteDataset(tracks, spec, n, t, in);
    H5Gclose(tracks);
  }
  H5Fclose(file);
}

// Overwrites a few byte ranges of the file's first global heap collection with fuzzer bytes.
void DamageHeapCollection(const std::filesystem::path& path, FuzzedDataProvider& in) {
  const int edits = in.ConsumeIntegralInRange<int>(0, 3);
  if (edits == 0) return;
  std::string bytes = lt3d::ReadFileBytes(path);
  const size_t begin = bytes.find(std::string("GCOL\x01", 5));
  if (begin == std::string::npos || begin + 16 > bytes.size()) return;
  uint64_t size = 0;
  std::memcpy(&size, &bytes[begin + 8], 8);
  size = std::min<uint64_t>(size, bytes.size() - begin);
  for (int i = 0; i < edits && size > 0; ++i) {
    const size_t at = begin + in.ConsumeIntegralInRange<size_t>(0, size - 1);
    const std::vector<uint8_t> patch =
        in.ConsumeBytes<uint8_t>(in.ConsumeIntegralInRange<size_t>(1, 16));
    for (size_t k = 0; k < patch.size() && at + k < bytes.size(); ++k)
      bytes[at + k] = static_cast<char>(patch[k]);
  }
  lt3d::WriteFileAtomic(path, bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  const std::filesystem::path path = lt3d::fuzz::TempInputPath(".h5");
  WritePredictionFile(path, in);
  DamageHeapCollection(path, in);
  lt3d::IsLt3dHdf5(path);
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] {
    std::string name;
    lt3d::ReadPredictionHdf5(path, &name);
  });
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] { lt3d::ReadTrackSetHdf5(path); });
  lt3d::fuzz::ExpectOnlyLt3dErrors([&] { lt3d::DescribeFile(path); });
  return 0;
}
