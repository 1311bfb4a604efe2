# lt3d_tracker: the seed paper's 3D tracker in LibTorch (see tracker.md and tracker/tracker.h).
# Global imported targets: lt3d (apps/) links lt3d_tracker and so needs to see torch's targets.
set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)
find_package(Torch REQUIRED)
# Distributed training: libtorch_cpu carries c10d (ProcessGroupGloo, TCPStore), but TorchConfig
# exposes neither its switch nor gloo, whose headers ProcessGroupGloo.hpp includes (libgloo-dev).
find_package(Gloo CONFIG REQUIRED)
lt3d_add_library(NAME tracker
  SRCS config.cc distributed.cc flow_cue.cc model.cc probe.cc train.cc track.cc
  DEPS lt3d_core lt3d_synth lt3d_metrics lt3d_lifting lt3d_baselines opencv_video nlohmann_json::nlohmann_json ${TORCH_LIBRARIES} gloo)
set_source_files_properties(distributed.cc PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO)
# apps/cmd_train.cc and apps/cmd_track.cc compile their commands only where this is defined.
target_compile_definitions(lt3d_tracker PUBLIC LT3D_HAVE_TRACKER=1)
target_compile_definitions(lt3d_tracker PRIVATE LT3D_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
lt3d_add_test(MODULE tracker SRCS model_test.cc gate_test.cc train_test.cc frame_cache_test.cc flow_cue_test.cc distributed_test.cc DEPS lt3d_tracker)
if(TARGET lt3d_tracker_test)
  # distributed_test.cc runs ranks as real `lt3d train` processes.
  add_dependencies(lt3d_tracker_test lt3d)
  target_compile_definitions(lt3d_tracker_test PRIVATE LT3D_BIN="$<TARGET_FILE:lt3d>")
endif()
