find_package(GTest REQUIRED)
add_compile_options(${DEPTHGRASP_GLUE_OPTIONS})
include(GoogleTest)

# Replays recordings through Debian's fakenect (libfreenect's playback), with live mode.
if(DEPTHGRASP_LIVE)
  add_executable(fakenect_dump tools/fakenect_dump.c)
  target_link_libraries(fakenect_dump PRIVATE freenect_sync)
  set(DEPTHGRASP_FAKENECT_DUMP "$<TARGET_FILE:fakenect_dump>")
endif()

# The arm firmware in simavr (an ATmega328P with its UART on a pty), for the
# test that drives it through `depthgrasp arm --serial`.
find_program(AVR_GCC avr-gcc)
find_path(SIMAVR_INCLUDE_DIR simavr/sim_avr.h)
find_library(SIMAVR_LIBRARY simavr)
find_library(SIMAVR_PARTS_LIBRARY simavrparts)
set(DEPTHGRASP_ARM_SIM "")
set(DEPTHGRASP_ARM_FIRMWARE "")
if(AVR_GCC AND SIMAVR_INCLUDE_DIR AND SIMAVR_LIBRARY AND SIMAVR_PARTS_LIBRARY)
  set(fw_dir ${CMAKE_BINARY_DIR}/firmware)
  add_custom_command(
    OUTPUT ${fw_dir}/arm.elf
    COMMAND ${CMAKE_COMMAND} -E make_directory ${fw_dir}
    COMMAND make -s -C ${PROJECT_SOURCE_DIR}/firmware/arm OUT=${fw_dir} ${fw_dir}/arm.elf
    DEPENDS ${PROJECT_SOURCE_DIR}/firmware/arm/arm.ino ${PROJECT_SOURCE_DIR}/firmware/arm/main.c
            ${PROJECT_SOURCE_DIR}/firmware/arm/Makefile
    COMMENT "arm firmware for the ATmega328P (avr-gcc)")
  add_custom_target(arm_firmware DEPENDS ${fw_dir}/arm.elf)
  add_executable(arm_sim tools/arm_sim.c)
  target_include_directories(arm_sim PRIVATE ${SIMAVR_INCLUDE_DIR}/simavr)
  target_link_libraries(arm_sim PRIVATE ${SIMAVR_LIBRARY} ${SIMAVR_PARTS_LIBRARY} Threads::Threads util)
  add_dependencies(arm_sim arm_firmware)
  set(DEPTHGRASP_ARM_SIM "$<TARGET_FILE:arm_sim>")
  set(DEPTHGRASP_ARM_FIRMWARE "${fw_dir}/arm.elf")
else()
  message(STATUS "avr-gcc or simavr not found: the arm firmware test is skipped")
endif()

# One test binary per module (tests/<module>/), after COLMAP's COLMAP_ADD_TEST:
# a failure names its module ("tracking.Kalman.CoastsThroughShortLosses") and a
# change to one library relinks only the suites that use it.
function(depthgrasp_add_test module)
  # RUNS_PROGRAM: the tests run the depthgrasp program (DEPTHGRASP_BIN), which
  # is then built first; RUNS_ARM_SIM: the arm firmware in simavr. The others
  # need only the libraries they link.
  cmake_parse_arguments(T "RUNS_PROGRAM;RUNS_ARM_SIM" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set(target ${module}_tests)
  add_executable(${target} ${T_SOURCES})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(${target} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(${target} PRIVATE
    DEPTHGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FAKENECT_DUMP_TOOL="${DEPTHGRASP_FAKENECT_DUMP}"
    ARM_SIM_TOOL="${DEPTHGRASP_ARM_SIM}"
    ARM_FIRMWARE="${DEPTHGRASP_ARM_FIRMWARE}")
  if(DEPTHGRASP_LIVE)
    target_compile_definitions(${target} PRIVATE DEPTHGRASP_LIVE=1)
    add_dependencies(${target} fakenect_dump)
  endif()
  if(DEPTHGRASP_SANITIZE)
    target_compile_definitions(${target} PRIVATE DEPTHGRASP_SANITIZED=1)
  endif()
  target_link_libraries(${target} PRIVATE ${T_LIBS} opencv_imgcodecs GTest::gtest_main)
  add_dependencies(${target} dg_media dg_pcl)
  if(T_RUNS_PROGRAM)
    target_compile_definitions(${target} PRIVATE DEPTHGRASP_BIN="$<TARGET_FILE:depthgrasp>")
    add_dependencies(${target} depthgrasp)
  endif()
  if(T_RUNS_ARM_SIM AND TARGET arm_sim)
    add_dependencies(${target} arm_sim)
  endif()
  depthgrasp_target_defaults(${target})
  set_target_properties(${target} PROPERTIES ${DEPTHGRASP_GLUE_UNITY})
  gtest_discover_tests(${target} TEST_PREFIX "${module}." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT})
endfunction()

depthgrasp_add_test(core
  SOURCES core/plot_test.cc core/stats_test.cc core/output_test.cc
  LIBS dg_core)
depthgrasp_add_test(io
  SOURCES io/pnm_test.cc io/fakenect_test.cc io/raw_stream_test.cc io/cloud_writers_test.cc io/fakenect_playback_test.cc
          io/formats_test.cc
  LIBS dg_io dg_synth OpenEXR::OpenEXR ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES} ${DEPTHGRASP_ROSBAG_LIBRARIES})
# The format tests write bags with rosbag itself.
set_source_files_properties(io/formats_test.cc PROPERTIES COMPILE_OPTIONS "${DEPTHGRASP_ROSBAG_COMPILE_OPTIONS}"
                            SKIP_UNITY_BUILD_INCLUSION ON)
depthgrasp_add_test(camera
  SOURCES camera/depth_model_test.cc camera/back_projector_test.cc camera/registration_test.cc camera/calibration_test.cc
  LIBS dg_camera opencv_rgbd yaml-cpp)
depthgrasp_add_test(calibration
  SOURCES calibration/intrinsics_test.cc
  LIBS dg_calibration dg_synth)
depthgrasp_add_test(tracking
  SOURCES tracking/circle_fit_test.cc tracking/kalman_test.cc tracking/tracker_test.cc tracking/hand_detector_test.cc tracking/hand_stages_test.cc tracking/evaluation_test.cc tracking/background_test.cc
  LIBS dg_tracking dg_synth)
depthgrasp_add_test(synth
  SOURCES synth/sensor_test.cc
  LIBS dg_synth)
depthgrasp_add_test(haptics
  SOURCES haptics/simulation_test.cc haptics/udp_test.cc
  LIBS dg_haptics)
depthgrasp_add_test(apps
  SOURCES apps/pen_test.cc apps/arm_test.cc apps/gestures_test.cc apps/app_registry_test.cc
  LIBS dg_apps dg_tracking)
# The commands' library functions end to end: calibrate, track (the tracker's
# acceptance over the synthetic scenes and real frames), evaluate, simulate (the
# paper's experiment), convert and the applications. The gesture acceptance test
# renders three minute-long scenes.
depthgrasp_add_test(pipeline RUNS_ARM_SIM TIMEOUT 900
  SOURCES pipeline/convert_test.cc pipeline/pen_run_test.cc pipeline/arm_run_test.cc pipeline/gestures_run_test.cc
          pipeline/formats_run_test.cc pipeline/calibrate_test.cc pipeline/plane_fit_test.cc
          pipeline/track_run_test.cc pipeline/tracker_acceptance_test.cc pipeline/labels_test.cc
          pipeline/experiment_test.cc
  LIBS dg_pipeline dg_synth opencv_rgbd OpenEXR::OpenEXR ${PCL_IO_LIBRARIES} ${PCL_COMMON_LIBRARIES} ${DEPTHGRASP_ROSBAG_LIBRARIES})
set_source_files_properties(pipeline/formats_run_test.cc PROPERTIES COMPILE_OPTIONS "${DEPTHGRASP_ROSBAG_COMPILE_OPTIONS}"
                            SKIP_UNITY_BUILD_INCLUSION ON)
# The command line: its shared flags, and the depthgrasp binary run as a user runs it.
depthgrasp_add_test(cli RUNS_PROGRAM
  SOURCES cli/cli_test.cc cli/flags_test.cc cli/batch_command_line_test.cc
  LIBS dg_commands)
if(DEPTHGRASP_LIVE)
  depthgrasp_add_test(live RUNS_PROGRAM
    SOURCES live/live_test.cc
    LIBS dg_live dg_pipeline)
endif()

# The Python module (pytest): each file a test, run by Debian's interpreter on
# the build tree's package.
if(DEPTHGRASP_WITH_PYTHON)
  file(GLOB DEPTHGRASP_PYTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(t ${DEPTHGRASP_PYTESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python.${name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;DEPTHGRASP_BIN=$<TARGET_FILE:depthgrasp>;DEPTHGRASP_SANITIZED=$<BOOL:${DEPTHGRASP_SANITIZE}>"
      TIMEOUT 300)
  endforeach()
  # Every command line of the README and docs/, one after another (Release: 2 min).
  set_tests_properties(python.test_docs PROPERTIES TIMEOUT 900)
endif()

# `batch slurm` on a real single-node Slurm started for the test (scripts/slurm_local.sh).
if(DEPTHGRASP_WITH_PYTHON)
  add_test(NAME slurm.batch
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm_local.sh
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/slurm
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/slurm)
  set_tests_properties(slurm.batch PROPERTIES
    ENVIRONMENT "DEPTHGRASP_BIN=$<TARGET_FILE:depthgrasp>" TIMEOUT 900)
endif()
