# lt3d_python: the `lt3d` Python package, a pybind11 extension `_lt3d` over the library calls of
# every module above (metrics, loaders, lifting, reports) plus the pure-Python shells in lt3d/.
# The package is assembled in ${PROJECT_BINARY_DIR}/python/lt3d, so that
# PYTHONPATH=build/python /usr/bin/python3 -c "import lt3d" works without installing; setup.py
# (pip install .) drives this same target.
set(LT3D_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/lt3d)

pybind11_add_module(lt3d_python MODULE NO_EXTRAS
  array_args.cc
  bind_data.cc
  bind_metrics.cc
  module.cc)
target_link_libraries(lt3d_python PRIVATE lt3d_reports lt3d_data_manifest lt3d_synth lt3d_loaders lt3d_lifting
                                          lt3d_metrics lt3d_core)
target_include_directories(lt3d_python PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(lt3d_python PROPERTIES
  OUTPUT_NAME _lt3d
  LIBRARY_OUTPUT_DIRECTORY ${LT3D_PYTHON_PACKAGE_DIR})

# The Python files of the package, copied beside the extension at build time.
file(GLOB LT3D_PYTHON_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/lt3d/*.py
  ${CMAKE_CURRENT_SOURCE_DIR}/lt3d/*.pyi
  ${CMAKE_CURRENT_SOURCE_DIR}/lt3d/py.typed)
set(LT3D_PYTHON_COPIES)
foreach(source ${LT3D_PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${LT3D_PYTHON_PACKAGE_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source}
                             ${LT3D_PYTHON_PACKAGE_DIR}/${name}
                     DEPENDS ${source})
  list(APPEND LT3D_PYTHON_COPIES ${LT3D_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(lt3d_python_files ALL DEPENDS ${LT3D_PYTHON_COPIES})
add_dependencies(lt3d_python lt3d_python_files)
