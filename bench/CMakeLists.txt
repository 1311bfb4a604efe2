# Benchmarks (throughput against naive references in the same process).
lt3d_add_bench(NAME lifting SRCS lifting_bench.cc DEPS lt3d_lifting)
lt3d_add_bench(NAME synth SRCS synth_bench.cc DEPS lt3d_synth)
lt3d_add_bench(NAME metrics SRCS metrics_bench.cc DEPS lt3d_metrics)
if(TARGET lt3d_baselines AND LT3D_WITH_TORCH)
  lt3d_add_bench(NAME sceneflow SRCS sceneflow_bench.cc DEPS lt3d_baselines lt3d_synth lt3d_metrics)
endif()
