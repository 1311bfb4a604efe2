# The peers' published numbers (reports/published/*.json), embedded like the data manifests.
file(GLOB LT3D_PUBLISHED_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/published/*.json)
set(LT3D_EMBEDDED_PUBLISHED ${CMAKE_CURRENT_BINARY_DIR}/published_embedded.cc)
add_custom_command(
  OUTPUT ${LT3D_EMBEDDED_PUBLISHED}
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/published -DOUT=${LT3D_EMBEDDED_PUBLISHED}
          -DNAMESPACE=lt3d::reports -DFUNCTION=EmbeddedPublishedTexts
          -P ${PROJECT_SOURCE_DIR}/data_manifest/embed_manifests.cmake
  DEPENDS ${LT3D_PUBLISHED_FILES} ${PROJECT_SOURCE_DIR}/data_manifest/embed_manifests.cmake
  COMMENT "Embedding published reference numbers")

lt3d_add_library(NAME reports
  SRCS
    compare.cc
    paper_tables.cc
    published.cc
    ${LT3D_EMBEDDED_PUBLISHED}
    report_html.cc
    renders.cc
    reproduce.cc
    shard.cc
    suite.cc
    tables.cc
  DEPS
    lt3d_core
    lt3d_synth
    nlohmann_json::nlohmann_json)
target_sources(lt3d_reports PRIVATE evaluate.cc lift_command.cc model_baselines.cc)
target_link_libraries(lt3d_reports PUBLIC lt3d_loaders lt3d_data_manifest lt3d_lifting lt3d_metrics lt3d_baselines)
# The tracker's methods run in reproduce when the build has LibTorch (LT3D_HAVE_TRACKER).
if(TARGET lt3d_tracker)
  target_link_libraries(lt3d_reports PUBLIC lt3d_tracker)
endif()
lt3d_add_test(MODULE reports SRCS compare_test.cc evaluate_test.cc real_baselines_test.cc report_html_test.cc tables_test.cc published_test.cc renders_test.cc shard_test.cc DEPS lt3d_reports)
