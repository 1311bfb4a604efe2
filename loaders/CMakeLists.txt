# lt3d_loaders: one loader per dataset format, the loader registry and data specs (README,
# Architecture). Other loaders add their sources below with target_sources lines.
set(lt3d_loaders_deps lt3d_core opencv_videoio)
if(TARGET lt3d_synth)
  list(APPEND lt3d_loaders_deps lt3d_synth)
endif()

lt3d_add_library(NAME loaders
  SRCS
    data_spec.cc
    registry.cc
  DEPS
    ${lt3d_loaders_deps})

lt3d_add_test(MODULE loaders
  SRCS
    data_spec_test.cc
  DEPS
    lt3d_loaders)
target_sources(lt3d_loaders PRIVATE flyingthings.cc)
target_sources(lt3d_loaders PRIVATE kubric.cc)
target_sources(lt3d_loaders_test PRIVATE flyingthings_test.cc)
target_sources(lt3d_loaders_test PRIVATE kubric_test.cc)
