set(DEPTHGRASP_COMMANDS main.cc convert.cc synth.cc info.cc preset.cc track.cc simulate.cc demo.cc calibrate.cc pen.cc arm.cc gestures.cc app_flags.cc batch.cc)
if(DEPTHGRASP_LIVE)
  list(APPEND DEPTHGRASP_COMMANDS live.cc)
endif()
# Flags shared by the commands and by the Python module (the same names).
add_library(dg_cli STATIC common.cc)
target_include_directories(dg_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dg_cli PUBLIC dg_tracking CLI11::CLI11)
depthgrasp_target_defaults(dg_cli)

add_executable(depthgrasp ${DEPTHGRASP_COMMANDS})
add_dependencies(depthgrasp dg_media)
target_include_directories(depthgrasp PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(depthgrasp PRIVATE DEPTHGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(depthgrasp PRIVATE dg_cli dg_pipeline dg_synth CLI11::CLI11)
if(DEPTHGRASP_LIVE)
  target_link_libraries(depthgrasp PRIVATE dg_live)
  target_compile_definitions(depthgrasp PRIVATE DEPTHGRASP_LIVE=1)
endif()
depthgrasp_target_defaults(depthgrasp)

# `cmake --install build`: the command and its media plugin (../lib, where it looks).
install(TARGETS depthgrasp RUNTIME DESTINATION bin)
install(TARGETS dg_media LIBRARY DESTINATION lib)
