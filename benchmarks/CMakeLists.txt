find_package(benchmark REQUIRED)

add_executable(depth_to_xyz_benchmark depth_to_xyz_benchmark.cc)
target_compile_definitions(depth_to_xyz_benchmark PRIVATE DEPTHGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(depth_to_xyz_benchmark PRIVATE dg_camera dg_io dg_synth opencv_rgbd benchmark::benchmark)
depthgrasp_target_defaults(depth_to_xyz_benchmark)

add_executable(synth_benchmark synth_benchmark.cc)
target_link_libraries(synth_benchmark PRIVATE dg_synth benchmark::benchmark)
depthgrasp_target_defaults(synth_benchmark)

add_executable(tracker_benchmark tracker_benchmark.cc)
target_link_libraries(tracker_benchmark PRIVATE dg_tracking dg_synth benchmark::benchmark)
depthgrasp_target_defaults(tracker_benchmark)

add_executable(apps_benchmark apps_benchmark.cc)
target_link_libraries(apps_benchmark PRIVATE dg_apps dg_synth benchmark::benchmark)
depthgrasp_target_defaults(apps_benchmark)

add_executable(haptics_benchmark haptics_benchmark.cc)
target_link_libraries(haptics_benchmark PRIVATE dg_haptics benchmark::benchmark)
depthgrasp_target_defaults(haptics_benchmark)

add_executable(haptic_loop_benchmark haptic_loop_benchmark.cc)
target_link_libraries(haptic_loop_benchmark PRIVATE dg_haptics benchmark::benchmark)
depthgrasp_target_defaults(haptic_loop_benchmark)

add_executable(calibration_benchmark calibration_benchmark.cc)
target_link_libraries(calibration_benchmark PRIVATE dg_calibration dg_synth opencv_calib3d benchmark::benchmark)
depthgrasp_target_defaults(calibration_benchmark)

# The peer of benchmarks/convert_scaling.sh: the hand-written PCL loop a researcher
# writes instead, built from the shared anchors as they are.
set(DEPTHGRASP_ANCHORS "${PROJECT_SOURCE_DIR}/../shared/anchors" CACHE PATH "peer programs to benchmark against")
if(EXISTS "${DEPTHGRASP_ANCHORS}/plain_pcl_convert.cc")
  add_executable(plain_pcl_convert "${DEPTHGRASP_ANCHORS}/plain_pcl_convert.cc")
  target_include_directories(plain_pcl_convert SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(plain_pcl_convert PRIVATE ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES})
endif()

add_executable(cloud_writer_benchmark cloud_writer_benchmark.cc)
target_compile_definitions(cloud_writer_benchmark PRIVATE DEPTHGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(cloud_writer_benchmark PRIVATE dg_camera dg_io dg_synth OpenEXR::OpenEXR benchmark::benchmark)
depthgrasp_target_defaults(cloud_writer_benchmark)

# The I/O floor of convert_scaling.sh: the same reads and writes, nothing else.
add_executable(io_floor io_floor.cc)
depthgrasp_target_defaults(io_floor)
