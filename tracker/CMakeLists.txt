# lt3d_tracker: the seed paper's 3D tracker in LibTorch (see tracker.md and tracker/tracker.h).
# Global imported targets: lt3d (apps/) links lt3d_tracker and so needs to see torch's targets.
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
find_package(Torch REQUIRED)
lt3d_add_library(NAME tracker
  SRCS config.cc model.cc probe.cc train.cc track.cc
  DEPS lt3d_core lt3d_synth lt3d_metrics nlohmann_json::nlohmann_json ${TORCH_LIBRARIES})
# apps/cmd_train.cc and apps/cmd_track.cc compile their commands only where this is defined.
target_compile_definitions(lt3d_tracker PUBLIC LT3D_HAVE_TRACKER=1)
target_compile_definitions(lt3d_tracker PRIVATE LT3D_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
lt3d_add_test(MODULE tracker SRCS model_test.cc gate_test.cc train_test.cc DEPS lt3d_tracker)
