lt3d_add_library(NAME reports
  SRCS
    reproduce.cc
    suite.cc
  DEPS
    lt3d_core
    lt3d_synth
    nlohmann_json::nlohmann_json)
