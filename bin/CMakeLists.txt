add_executable(depthgrasp main.cc common.cc convert.cc synth.cc info.cc preset.cc track.cc simulate.cc)
target_include_directories(depthgrasp PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(depthgrasp PRIVATE dg_pipeline dg_synth CLI11::CLI11)
depthgrasp_target_defaults(depthgrasp)
