lt3d_add_library(NAME synth
  SRCS
    options.cc
    scene.cc
    synth.cc
    texture.cc
  DEPS
    lt3d_core)

lt3d_add_test(MODULE synth
  SRCS
    scene_test.cc
    synth_test.cc
  DEPS
    lt3d_synth)
target_sources(lt3d_synth PRIVATE write_flyingthings.cc)
target_sources(lt3d_synth PRIVATE write_kubric.cc)
target_sources(lt3d_synth PRIVATE write_pointodyssey.cc)
target_sources(lt3d_synth PRIVATE write_lsfodyssey.cc)
target_sources(lt3d_synth PRIVATE write_tapvid3d.cc)
target_sources(lt3d_synth PRIVATE write_format.cc)
