# lt3d_baselines: 2D trackers lifted to 3D, and scene-flow chaining (see README, Architecture).
set(LT3D_BASELINES_DEPS lt3d_core opencv_core opencv_imgproc opencv_video)
if(TARGET lt3d_lifting)
  list(APPEND LT3D_BASELINES_DEPS lt3d_lifting)
endif()

lt3d_add_library(NAME baselines
  SRCS
    dense_flow.cc
    external2d.cc
    klt.cc
    oracle2d.cc
    point_grid.cc
    registry.cc
    scene_flow.cc
    tracker2d.cc
  DEPS
    ${LT3D_BASELINES_DEPS})

lt3d_add_test(MODULE baselines
  SRCS
    baselines_test.cc
    trackers2d_test.cc
  DEPS
    lt3d_baselines)
