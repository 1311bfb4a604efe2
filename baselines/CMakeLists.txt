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
    neural_flow.cc
    oracle2d.cc
    point_grid.cc
    registry.cc
    scene_flow.cc
    static_queries.cc
    tracker2d.cc
  DEPS
    ${LT3D_BASELINES_DEPS})
# The neural scene-flow estimators (NSFP, FastNSF) need LibTorch; without it they are not registered.
if(LT3D_WITH_TORCH)
  set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
  find_package(Torch REQUIRED)
  target_sources(lt3d_baselines PRIVATE nsfp.cc fastnsf.cc)
  target_link_libraries(lt3d_baselines PUBLIC ${TORCH_LIBRARIES})
  target_compile_definitions(lt3d_baselines PUBLIC LT3D_HAVE_TORCH=1)
endif()

lt3d_add_test(MODULE baselines
  SRCS
    baselines_test.cc
    trackers2d_test.cc
  DEPS
    lt3d_baselines)
if(LT3D_WITH_TORCH AND TARGET lt3d_baselines_test)
  target_sources(lt3d_baselines_test PRIVATE neural_flow_test.cc)
endif()
