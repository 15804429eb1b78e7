# The Python module: `import depthgrasp` (package python/depthgrasp, the
# extension depthgrasp/_core built from the same library targets). In the build
# tree: PYTHONPATH=build/python. `cmake --install` puts it into site-packages.
# NO_EXTRAS: no link-time optimisation: its serial LTRANS doubled the module's build, and
# tracking through Python measured the same without it (benchmarks/README.md).
pybind11_add_module(dg_python MODULE NO_EXTRAS bindings.cc)
set_target_properties(dg_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/depthgrasp)
target_link_libraries(dg_python PRIVATE dg_commands)
depthgrasp_target_defaults(dg_python)
add_dependencies(dg_python dg_media dg_pcl)

set(DEPTHGRASP_PY_SOURCES __init__.py readers.py notebook.py)
set(copied)
foreach(f ${DEPTHGRASP_PY_SOURCES})
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/depthgrasp/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/depthgrasp/${f}
                             ${CMAKE_BINARY_DIR}/python/depthgrasp/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/depthgrasp/${f})
  list(APPEND copied ${CMAKE_BINARY_DIR}/python/depthgrasp/${f})
endforeach()
add_custom_target(dg_python_sources ALL DEPENDS ${copied})
add_dependencies(dg_python dg_python_sources)

install(TARGETS dg_python LIBRARY DESTINATION ${DEPTHGRASP_PYTHON_SITE}/depthgrasp)
install(FILES ${copied} DESTINATION ${DEPTHGRASP_PYTHON_SITE}/depthgrasp)
install(TARGETS dg_media dg_pcl LIBRARY DESTINATION ${DEPTHGRASP_PYTHON_SITE}/depthgrasp)
