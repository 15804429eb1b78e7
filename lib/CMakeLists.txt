# One target per module; layers, lowest first: core -> io, camera -> calibration, tracking, synth -> haptics, apps -> live, pipeline -> commands.
function(depthgrasp_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(dg_${name} STATIC ${M_SOURCES})
  target_include_directories(dg_${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib ${CMAKE_BINARY_DIR}/generated)
  target_link_libraries(dg_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  depthgrasp_target_defaults(dg_${name})
endfunction()

depthgrasp_module(core
  SOURCES core/error.cc core/progress.cc core/output.cc core/parallel.cc core/interrupt.cc core/csv.cc core/stats.cc
          core/media.cc core/plugin.cc core/files.cc core/serial.cc core/plot.cc
  PUBLIC_DEPS opencv_core nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS ${CMAKE_DL_LIBS} opencv_imgproc)

# OpenCV's imgcodecs, videoio and highgui, loaded by core/media.cc on first use:
# a plugin beside the depthgrasp binary (see core/media.h for why; core/plugin.h loads it).
add_library(dg_media MODULE media/opencv_media.cc)
set_target_properties(dg_media PROPERTIES OUTPUT_NAME depthgrasp_media PREFIX lib
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_include_directories(dg_media PRIVATE ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(dg_media PRIVATE opencv_imgcodecs opencv_videoio opencv_highgui opencv_core)
depthgrasp_target_defaults(dg_media)
target_compile_definitions(dg_core PRIVATE DEPTHGRASP_MEDIA_BUILD_PATH="$<TARGET_FILE:dg_media>")
add_dependencies(dg_core dg_media)

depthgrasp_module(io
  SOURCES io/pnm.cc io/fakenect.cc io/pgm_source.cc io/raw_stream.cc io/png_source.cc
          io/open_recording.cc io/cloud_writers.cc io/pcl_clouds.cc io/frame_source.cc io/tum.cc
          io/rosbag_source.cc
  PUBLIC_DEPS dg_core
  PRIVATE_DEPS OpenEXR::OpenEXR opencv_imgproc ${DEPTHGRASP_ROSBAG_LIBRARIES})
# rosbag's headers stay inside the one file that reads bags.
set_source_files_properties(io/rosbag_source.cc PROPERTIES COMPILE_OPTIONS "${DEPTHGRASP_ROSBAG_COMPILE_OPTIONS}"
                            SKIP_UNITY_BUILD_INCLUSION ON)

# ASCII clouds through PCL, loaded by io/pcl_clouds.cc on first use: libpcl_io
# brings VTK, about half the libraries the program would load (io/pcl_clouds.h).
add_library(dg_pcl MODULE media/pcl_clouds_plugin.cc)
set_target_properties(dg_pcl PROPERTIES OUTPUT_NAME depthgrasp_pcl PREFIX lib
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_include_directories(dg_pcl PRIVATE ${PROJECT_SOURCE_DIR}/lib)
target_include_directories(dg_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(dg_pcl PRIVATE ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES} opencv_core)
depthgrasp_target_defaults(dg_pcl)
target_compile_definitions(dg_io PRIVATE DEPTHGRASP_PCL_BUILD_PATH="$<TARGET_FILE:dg_pcl>")
add_dependencies(dg_io dg_pcl)

depthgrasp_module(camera
  SOURCES camera/depth_model.cc camera/depth_frame.cc camera/pinhole.cc camera/back_projector.cc camera/registration.cc
          camera/calibration.cc camera/disparity_distortion.cc camera/calibration_export.cc
  PUBLIC_DEPS dg_core opencv_calib3d opencv_imgproc)

depthgrasp_module(calibration
  SOURCES calibration/intrinsics.cc calibration/depth_fit.cc calibration/plane_fit.cc calibration/report.cc
  PUBLIC_DEPS dg_camera
  PRIVATE_DEPS Ceres::ceres opencv_calib3d opencv_imgproc)

depthgrasp_module(tracking
  SOURCES tracking/observation.cc tracking/kalman.cc tracking/circle_fit.cc tracking/hand_detector.cc tracking/tracker.cc tracking/overlay.cc tracking/evaluation.cc
          tracking/session.cc tracking/background.cc tracking/labels.cc
          tracking/hand/stage.cc tracking/hand/segment.cc tracking/hand/support_plane.cc tracking/hand/palm.cc
          tracking/hand/fingertips.cc tracking/hand/identity.cc tracking/hand/wrist.cc
  PUBLIC_DEPS dg_camera dg_io opencv_video opencv_imgproc
  PRIVATE_DEPS ${PCL_SAMPLE_CONSENSUS_LIBRARIES})
target_include_directories(dg_tracking SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# Eigen vectors cross into PCL's libraries (plane coefficients), which use
# glibc's malloc for them; Eigen switches to its own aligned allocator under
# AddressSanitizer, and a vector PCL allocated would then be freed here by the
# other one. glibc's 16-byte alignment is Eigen's need on x86-64 in every build.
target_compile_definitions(dg_tracking PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)

depthgrasp_module(haptics
  SOURCES haptics/proxy.cc haptics/simulation.cc haptics/sinks.cc haptics/driver.cc
  PUBLIC_DEPS dg_core
  PRIVATE_DEPS ${ODE_LIBRARIES})
target_include_directories(dg_haptics SYSTEM PRIVATE ${ODE_INCLUDE_DIRS})

# Applications of the second source paper on the trackers: pen, gestures, arm.
depthgrasp_module(apps
  SOURCES apps/pen.cc apps/arm.cc apps/gestures.cc apps/app_run.cc
  PUBLIC_DEPS dg_tracking
  PRIVATE_DEPS opencv_imgproc)

depthgrasp_module(pipeline
  SOURCES pipeline/convert.cc pipeline/track.cc pipeline/simulate.cc pipeline/calibrate.cc pipeline/demo.cc
          pipeline/pen.cc pipeline/arm.cc pipeline/gestures.cc
          pipeline/recording_calibration.cc
  PUBLIC_DEPS dg_io dg_camera dg_tracking dg_haptics dg_calibration dg_synth dg_apps
  PRIVATE_DEPS yaml-cpp opencv_imgproc)
target_compile_definitions(dg_pipeline PRIVATE DEPTHGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(dg_pipeline PRIVATE ${DEPTHGRASP_GLUE_OPTIONS})
set_target_properties(dg_pipeline PROPERTIES ${DEPTHGRASP_GLUE_UNITY})

depthgrasp_module(synth
  SOURCES synth/geometry.cc synth/render.cc synth/sensor.cc synth/hand.cc synth/sequences.cc
          synth/chessboard.cc synth/recording.cc
  PUBLIC_DEPS dg_io dg_camera)

# Live mode: the offline objects fed by a Kinect through libfreenect.
if(DEPTHGRASP_LIVE)
  pkg_check_modules(FREENECT REQUIRED libfreenect)
  depthgrasp_module(live
    SOURCES live/freenect_source.cc live/live.cc
    PUBLIC_DEPS dg_tracking dg_haptics dg_apps dg_io
    PRIVATE_DEPS ${FREENECT_LIBRARIES} opencv_imgproc)
  target_include_directories(dg_live SYSTEM PRIVATE ${FREENECT_INCLUDE_DIRS})
endif()

# The commands: each one's flags, the flags they share (one table, which batch
# uses for its children's command lines too) and batch itself.
set(DEPTHGRASP_COMMAND_SOURCES
  commands/commands.cc commands/flags.cc commands/app_flags.cc commands/convert.cc commands/synth.cc
  commands/info.cc commands/preset.cc commands/track.cc commands/simulate.cc commands/demo.cc
  commands/calibrate.cc commands/pen.cc commands/arm.cc commands/gestures.cc commands/batch.cc
  commands/batch_manifest.cc commands/batch_runner.cc commands/batch_report.cc commands/batch_slurm.cc
  commands/batch_files.cc)
if(DEPTHGRASP_LIVE)
  list(APPEND DEPTHGRASP_COMMAND_SOURCES commands/live.cc)
endif()
depthgrasp_module(commands
  SOURCES ${DEPTHGRASP_COMMAND_SOURCES}
  PUBLIC_DEPS dg_pipeline CLI11::CLI11
  PRIVATE_DEPS yaml-cpp opencv_imgproc)
if(DEPTHGRASP_LIVE)
  target_link_libraries(dg_commands PRIVATE dg_live)
  target_compile_definitions(dg_commands PRIVATE DEPTHGRASP_LIVE=1)
endif()
target_compile_options(dg_commands PRIVATE ${DEPTHGRASP_GLUE_OPTIONS})
set_target_properties(dg_commands PROPERTIES ${DEPTHGRASP_GLUE_UNITY})
