#include "core/hdf5_read_driver.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <new>
#include <vector>

namespace lt3d {
namespace {

// One open file. libhdf5 hands the driver back the H5FD_t it returned from Open, so `pub` must
// be the first member.
struct CheckedFile {
  H5FD_t pub;
  int fd = -1;
  haddr_t eoa = 0;
  haddr_t eof = 0;
  dev_t device = 0;
  ino_t inode = 0;
  // The superblock's "size of lengths" (2, 4 or 8 bytes); 0 when no superblock was found, in
  // which case libhdf5 cannot open the file either.
  unsigned sizeof_size = 0;
  // The collection checked last: libhdf5 reads a collection larger than its first guess (4 KiB)
  // in two parts, and the second part is not a collection of its own.
  haddr_t checked_begin = HADDR_UNDEF;
  haddr_t checked_end = HADDR_UNDEF;
};

CheckedFile* Cast(H5FD_t* file) { return reinterpret_cast<CheckedFile*>(file); }
const CheckedFile* Cast(const H5FD_t* file) { return reinterpret_cast<const CheckedFile*>(file); }

// Reads `size` bytes at `addr`; bytes past the end of the file read as zeros (as libhdf5's own
// sec2 driver does). False on an I/O error.
bool ReadAt(int fd, haddr_t eof, haddr_t addr, size_t size, uint8_t* out) {
  while (size > 0 && addr < eof) {
    const size_t want = static_cast<size_t>(std::min<haddr_t>(size, eof - addr));
    const ssize_t got = ::pread(fd, out, want, static_cast<off_t>(addr));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) return false;
    if (got == 0) break;  // the file shrank since it was opened
    out += got;
    addr += static_cast<haddr_t>(got);
    size -= static_cast<size_t>(got);
  }
  std::memset(out, 0, size);
  return true;
}

uint64_t DecodeLittleEndian(const uint8_t* p, unsigned bytes) {
  uint64_t value = 0;
  for (unsigned i = bytes; i-- > 0;) value = (value << 8) | p[i];
  return value;
}

size_t PaddedTo8(size_t n) { return (n + 7) & ~size_t{7}; }

// Where libhdf5 looks for the superblock: byte 0, then 512, 1024, 2048, ... (a user block
// before it). Returns the superblock's size of lengths, or 0 when there is none.
unsigned FindSizeOfLengths(int fd, haddr_t eof) {
  static const uint8_t kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  for (haddr_t addr = 0; addr < eof; addr = addr == 0 ? 512 : addr * 2) {
    uint8_t head[16];
    if (!ReadAt(fd, eof, addr, sizeof(head), head)) return 0;
    if (std::memcmp(head, kSignature, sizeof(kSignature)) != 0) continue;
    // Superblock versions 0 and 1 keep it at byte 14, versions 2 and 3 at byte 10.
    const unsigned size = head[8] <= 1 ? head[14] : head[10];
    return size == 2 || size == 4 || size == 8 ? size : 0;
  }
  return 0;
}

// Walks the objects of a global heap collection the way libhdf5 1.10's
// H5HG__cache_heap_deserialize does and says whether that walk stays inside the collection and
// ends. Layout (HDF5 file format, "Global Heap"): "GCOL", version, 3 reserved bytes, collection
// size; then objects of [index u16, reference count u16, 4 reserved bytes, size, data]; the
// collection's header, each object's header and each object's data are padded to 8 bytes.
// Index 0 is the free space, whose size covers its own header.
bool CollectionWalkEnds(const uint8_t* collection, size_t size, unsigned sizeof_size) {
  const size_t header = PaddedTo8(8 + sizeof_size);  // the collection's header and each object's
  size_t pos = header;
  while (pos < size) {
    const size_t room = size - pos;
    if (room < header) break;  // libhdf5 takes a tail too small for a header as free space
    const uint64_t index = DecodeLittleEndian(collection + pos, 2);
    const uint64_t object_size = DecodeLittleEndian(collection + pos + 8, sizeof_size);
    if (index > 0) {
      if (object_size > room - header) return false;
      pos += header + PaddedTo8(static_cast<size_t>(object_size));
    } else {
      // Size 0 never advances (the hang); a size past the end steps outside the collection.
      if (object_size == 0 || object_size > room) return false;
      pos += static_cast<size_t>(object_size);
    }
  }
  return true;
}

// False when the `size` bytes just read at `addr` begin a global heap collection libhdf5 cannot
// walk safely. Raw data that happens to start with the signature is checked too; it passes
// unless it also decodes as a collection that does not walk.
bool CollectionIsSafe(CheckedFile& file, haddr_t addr, const uint8_t* data, size_t size) {
  if (size < 5 || std::memcmp(data, "GCOL", 4) != 0 || data[4] != 1) return true;
  if (file.checked_begin != HADDR_UNDEF && addr > file.checked_begin && addr < file.checked_end)
    return true;
  const unsigned sizeof_size = file.sizeof_size;
  if (sizeof_size == 0) return false;
  uint8_t header[16];
  if (!ReadAt(file.fd, file.eof, addr, sizeof(header), header)) return false;
  const uint64_t collection_size = DecodeLittleEndian(header + 8, sizeof_size);
  if (collection_size < PaddedTo8(8 + sizeof_size) || collection_size > file.eof ||
      addr > file.eof - collection_size) {
    return false;
  }
  bool ends = false;
  if (collection_size <= size) {
    ends = CollectionWalkEnds(data, static_cast<size_t>(collection_size), sizeof_size);
  } else {
    std::vector<uint8_t> collection(static_cast<size_t>(collection_size));
    ends = ReadAt(file.fd, file.eof, addr, collection.size(), collection.data()) &&
           CollectionWalkEnds(collection.data(), collection.size(), sizeof_size);
  }
  if (ends) {
    file.checked_begin = addr;
    file.checked_end = addr + collection_size;
  }
  return ends;
}

// ---------------------------------------------------------------------------------------------
// The driver's callbacks (H5FD_class_t of libhdf5 1.10). Errors return a negative value or
// null; libhdf5 then reports its own "read failed" / "open failed" error.

H5FD_t* Open(const char* name, unsigned flags, hid_t /*fapl*/, haddr_t /*maxaddr*/) {
  if ((flags & (H5F_ACC_RDWR | H5F_ACC_TRUNC | H5F_ACC_CREAT | H5F_ACC_EXCL)) != 0) return nullptr;
  const int fd = ::open(name, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return nullptr;
  struct stat st {};
  auto* file = ::fstat(fd, &st) == 0 ? new (std::nothrow) CheckedFile() : nullptr;
  if (file == nullptr) {
    ::close(fd);
    return nullptr;
  }
  file->fd = fd;
  file->eof = static_cast<haddr_t>(st.st_size);
  file->device = st.st_dev;
  file->inode = st.st_ino;
  file->sizeof_size = FindSizeOfLengths(fd, file->eof);
  return &file->pub;
}

herr_t Close(H5FD_t* file) {
  CheckedFile* f = Cast(file);
  const int result = ::close(f->fd);
  delete f;
  return result == 0 ? 0 : -1;
}

// Orders files by device and inode, so that libhdf5 recognises one file opened twice.
int Compare(const H5FD_t* a, const H5FD_t* b) {
  const CheckedFile* fa = Cast(a);
  const CheckedFile* fb = Cast(b);
  if (fa->device != fb->device) return fa->device < fb->device ? -1 : 1;
  if (fa->inode != fb->inode) return fa->inode < fb->inode ? -1 : 1;
  return 0;
}

herr_t Query(const H5FD_t* /*file*/, unsigned long* flags) {
  // sec2's read-side features. Global heap reads reach the driver as raw data and bypass the
  // metadata accumulator, so accumulating metadata never hides a collection from the check.
  *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
           H5FD_FEAT_AGGREGATE_SMALLDATA;
  return 0;
}

haddr_t GetEoa(const H5FD_t* file, H5FD_mem_t /*type*/) { return Cast(file)->eoa; }

herr_t SetEoa(H5FD_t* file, H5FD_mem_t /*type*/, haddr_t addr) {
  Cast(file)->eoa = addr;
  return 0;
}

haddr_t GetEof(const H5FD_t* file, H5FD_mem_t /*type*/) { return Cast(file)->eof; }

herr_t Read(
    H5FD_t* file, H5FD_mem_t /*type*/, hid_t /*dxpl*/, haddr_t addr, size_t size, void* buffer) {
  CheckedFile* f = Cast(file);
  if (addr == HADDR_UNDEF || addr > f->eoa || size > f->eoa - addr) return -1;
  auto* out = static_cast<uint8_t*>(buffer);
  return ReadAt(f->fd, f->eof, addr, size, out) && CollectionIsSafe(*f, addr, out, size) ? 0 : -1;
}

herr_t Write(H5FD_t*, H5FD_mem_t, hid_t, haddr_t, size_t, const void*) { return -1; }

H5FD_class_t MakeDriverClass() {
  H5FD_class_t c{};
  c.name = "lt3d_checked_read";
  c.maxaddr = static_cast<haddr_t>(std::numeric_limits<off_t>::max());
  c.fc_degree = H5F_CLOSE_WEAK;
  c.open = Open;
  c.close = Close;
  c.cmp = Compare;
  c.query = Query;
  c.get_eoa = GetEoa;
  c.set_eoa = SetEoa;
  c.get_eof = GetEof;
  c.read = Read;
  c.write = Write;
  const H5FD_mem_t free_list_map[H5FD_MEM_NTYPES] = H5FD_FLMAP_DICHOTOMY;  // as sec2
  std::copy(std::begin(free_list_map), std::end(free_list_map), std::begin(c.fl_map));
  return c;
}

}  // namespace

hid_t OpenHdf5ForReading(const std::string& path) {
  static const H5FD_class_t driver_class = MakeDriverClass();
  static const hid_t driver = H5FDregister(&driver_class);
  if (driver < 0) return -1;
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0) return -1;
  hid_t file = -1;
  if (H5Pset_driver(fapl, driver, nullptr) >= 0) file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
  H5Pclose(fapl);
  return file;
}

}  // namespace lt3d
