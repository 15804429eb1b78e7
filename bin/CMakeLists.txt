add_compile_options(${DEPTHGRASP_GLUE_OPTIONS})
# The program: the command table of lib/commands behind one main.
add_executable(depthgrasp main.cc)
add_dependencies(depthgrasp dg_media dg_pcl)
target_link_libraries(depthgrasp PRIVATE dg_commands)
depthgrasp_target_defaults(depthgrasp)

# `cmake --install build`: the command and its plugins (../lib, where it looks).
install(TARGETS depthgrasp RUNTIME DESTINATION bin)
install(TARGETS dg_media dg_pcl LIBRARY DESTINATION lib)
install(FILES ${PROJECT_SOURCE_DIR}/notebooks-export/calibration_report.py DESTINATION share/depthgrasp)
