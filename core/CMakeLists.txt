lt3d_add_library(NAME core
  SRCS
    atomic_file.cc
    error.cc
    file_lock.cc
    file_info.cc
    flo.cc
    geometry.cc
    hdf5_io.cc
    hdf5_read_driver.cc
    huge_pages.cc
    image_io.cc
    npy.cc
    npz.cc
    parallel.cc
    pfm.cc
    prediction_file.cc
    progress.cc
    sequence.cc
    simd.cc
    tracks.cc
  DEPS
    Eigen3::Eigen
    fmt::fmt
    TBB::tbb
    nlohmann_json::nlohmann_json
    opencv_core
    opencv_imgcodecs
    opencv_imgproc
    OpenEXR::OpenEXR
    hdf5::hdf5_cpp
    hdf5::hdf5
    PkgConfig::LIBZIP
    ZLIB::ZLIB
    JPEG::JPEG
    Threads::Threads
    ${CMAKE_DL_LIBS})

# The HDF5 readers' regression inputs once made libhdf5 loop forever: a hang must fail.
lt3d_add_test(MODULE core
  TIMEOUT 300
  SRCS
    atomic_file_test.cc
    file_lock_test.cc
    file_info_test.cc
    flo_test.cc
    geometry_test.cc
    hdf5_io_test.cc
    image_io_test.cc
    npy_test.cc
    npz_test.cc
    parallel_test.cc
    pfm_test.cc
    simd_test.cc
    prediction_file_test.cc
  DEPS
    lt3d_core)
