// The HDF5 file driver lt3d reads files through: POSIX pread, read-only, plus a check of every
// global heap collection before libhdf5 parses it.
//
// Why: variable-length strings (every string attribute of the lt3d schema) live in global heap
// collections, and libhdf5 1.10 (Debian 12's libhdf5-103) walks a collection's objects with a
// step it takes from the file without checking it. A zeroed object header (a free-space object
// of size 0) makes the step 0, so H5Aread never returns; an object size reaching past the
// collection makes the walk read outside it or step backwards. The driver refuses to deliver
// such a collection, so libhdf5 fails the read and lt3d reports the file as damaged.
#pragma once

#include <hdf5.h>

#include <string>

namespace lt3d {

// Opens `path` read-only through the checking driver. Returns the file id, or a negative id when
// HDF5 cannot open the file. Call with Hdf5Mutex() held, like every HDF5 call.
hid_t OpenHdf5ForReading(const std::string& path);

}  // namespace lt3d
