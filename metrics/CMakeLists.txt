# lt3d_metrics: every benchmark metric of spec/metrics.md on flat arrays, TrackSet entry points,
# aggregation over videos and the golden-vector runner.
lt3d_add_library(NAME metrics
  SRCS
    aggregate.cc
    common.cc
    golden.cc
    horizon.cc
    novel_view.cc
    pointodyssey.cc
    reference.cc
    sceneflow.cc
    seed3d.cc
    tapvid.cc
    tapvid3d.cc
  DEPS
    lt3d_core
    nlohmann_json::nlohmann_json)

# The TAPVid-3D AVX2 kernels (tapvid3d_simd.h): one file with AVX2 and without FMA, so that its
# results are the SSE2 kernels' bit for bit, chosen at run time where the CPU has AVX2.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(lt3d_metrics PRIVATE tapvid3d_avx2.cc)
  set_source_files_properties(tapvid3d_avx2.cc PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mpopcnt;-mno-fma;-ffp-contract=off")
  target_compile_definitions(lt3d_metrics PRIVATE LT3D_HAVE_AVX2_KERNELS=1)
  # Their AVX-512 versions (F, BW, VL, DQ; still no FMA), chosen where the CPU has those. GCC 12's
  # AVX-512 headers start their results from a self-initialised `undefined` register, which
  # -Wmaybe-uninitialized and -Wuninitialized report at every inlined use: silenced for this file
  # alone.
  target_sources(lt3d_metrics PRIVATE tapvid3d_avx512.cc)
  set_source_files_properties(tapvid3d_avx512.cc PROPERTIES
    COMPILE_OPTIONS
      "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mpopcnt;-mno-fma;-ffp-contract=off;-Wno-maybe-uninitialized;-Wno-uninitialized")
  target_compile_definitions(lt3d_metrics PRIVATE LT3D_HAVE_AVX512_KERNELS=1)
endif()

lt3d_add_test(MODULE metrics
  SRCS
    golden_test.cc
    horizon_test.cc
    metrics_test.cc
  DEPS
    lt3d_metrics)
