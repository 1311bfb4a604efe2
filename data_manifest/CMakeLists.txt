find_package(OpenSSL REQUIRED)
file(GLOB LT3D_MANIFEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/manifests/*.json)
set(LT3D_EMBEDDED_MANIFESTS ${CMAKE_CURRENT_BINARY_DIR}/manifests_embedded.cc)
add_custom_command(
  OUTPUT ${LT3D_EMBEDDED_MANIFESTS}
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/manifests -DOUT=${LT3D_EMBEDDED_MANIFESTS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_manifests.cmake
  DEPENDS ${LT3D_MANIFEST_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_manifests.cmake
  COMMENT "Embedding data manifests")

lt3d_add_library(NAME data_manifest
  SRCS
    manifest.cc
    ${LT3D_EMBEDDED_MANIFESTS}
  DEPS
    lt3d_core
    lt3d_loaders
    OpenSSL::Crypto
    nlohmann_json::nlohmann_json)

lt3d_add_test(MODULE data_manifest
  SRCS
    manifest_test.cc
  DEPS
    lt3d_data_manifest)
