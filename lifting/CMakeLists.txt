lt3d_add_library(NAME lifting
  SRCS
    depth_sampling.cc
    lift.cc
    lift_kernels.cc
    novel_view.cc
    projection.cc
    world_cloud.cc
  DEPS
    lt3d_core)

lt3d_add_test(MODULE lifting
  SRCS
    depth_sampling_test.cc
    lift_kernels_test.cc
    lift_test.cc
    lsfodyssey_lift_test.cc
    novel_view_test.cc
    projection_test.cc
    world_cloud_test.cc
  DEPS
    lt3d_lifting)
