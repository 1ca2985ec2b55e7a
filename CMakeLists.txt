cmake_minimum_required(VERSION 3.16)
project(auv_docking LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# image_transport and rviz pull in Debian's ament-based pluginlib, whose CMake runs Python3 with
# ament_package: use catkin's (Debian's) python, not whatever python3 comes first on PATH. Set
# before the first find_package that reaches it.
if(PYTHON_EXECUTABLE AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE})
endif()
find_package(catkin REQUIRED COMPONENTS
  roscpp std_msgs geometry_msgs nav_msgs sensor_msgs image_transport rosgraph_msgs tf2 tf2_ros
  message_generation)
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(yaml-cpp REQUIRED)
# JSON output of the simulator layer, the run recorder and the tools (Debian nlohmann-json3-dev,
# header-only).
find_package(nlohmann_json 3 REQUIRED)
# Camera localization: AprilTag detection (Debian libapriltag-dev) and the image, warp and PnP
# maths (Debian libopencv-dev).
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
# The allocator of the executables that run the controller (tools and nodes):
# AUV_DOCKING_ALLOCATOR=tcmalloc (default; Debian libgoogle-perftools-dev), tcmalloc's
# thread-caching malloc, or libc. Ipopt allocates and frees its iterate vectors every iteration,
# and with libc's malloc a solve spends a measurable share of its instructions in malloc and free
# (results/bench.md#allocator). libc is for memory checkers (valgrind's memcheck, sanitizers),
# which replace libc's malloc. Linked into each executable, so that its malloc comes before
# libc's; the libraries leave the choice to the executable.
set(AUV_DOCKING_ALLOCATOR tcmalloc CACHE STRING "malloc of the tools and nodes: tcmalloc or libc")
set_property(CACHE AUV_DOCKING_ALLOCATOR PROPERTY STRINGS tcmalloc libc)
set(ALLOCATOR_LIBRARY "")
if(AUV_DOCKING_ALLOCATOR STREQUAL "tcmalloc")
  find_library(TCMALLOC_MINIMAL_LIBRARY NAMES tcmalloc_minimal)
  if(NOT TCMALLOC_MINIMAL_LIBRARY)
    message(FATAL_ERROR "AUV_DOCKING_ALLOCATOR=tcmalloc: libtcmalloc_minimal not found; install "
      "the Debian package libgoogle-perftools-dev (scripts/setup does), or configure with "
      "-DAUV_DOCKING_ALLOCATOR=libc")
  endif()
  set(ALLOCATOR_LIBRARY ${TCMALLOC_MINIMAL_LIBRARY})
elseif(NOT AUV_DOCKING_ALLOCATOR STREQUAL "libc")
  message(FATAL_ERROR "AUV_DOCKING_ALLOCATOR must be tcmalloc or libc, got '${AUV_DOCKING_ALLOCATOR}'")
endif()

# ROS messages of the MPC node (docking status, solver diagnostics, FOV geometry).
file(GLOB MSG_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/msg CONFIGURE_DEPENDS msg/*.msg)
if(MSG_FILES)
  add_message_files(FILES ${MSG_FILES})
  generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs)
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES auv_docking_model auv_docking_config
  CATKIN_DEPENDS roscpp std_msgs geometry_msgs nav_msgs tf2 tf2_ros message_runtime)

# ---------------------------------------------------------------------------
# Ipopt and the MPC's KKT solver (cmake/ipopt_kkt.cmake, docs/kkt_solver.md): the target
# auv_docking_ipopt; SparseLdl is built in as Ipopt's MA27 only where Ipopt has the HSL loader
# (AUV_DOCKING_HAVE_HSL_LOADER). -DIPOPT_INCLUDE_DIR=... selects Ipopt's headers.
# ---------------------------------------------------------------------------
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/ipopt_kkt.cmake)

# ---------------------------------------------------------------------------
# ROS-free core. Nothing here includes ros/, tf2_ros/ or rviz/. One library per folder of src/
# (the layout and the dependencies between them: README.md#source-layout; test/model/
# test_source_layout.cpp checks the includes of each folder against them):
#   (common)                include/auv_docking/common   header-only: ConfigError, formatNumber
#   auv_docking_model       src/model        Eigen only
#   auv_docking_config      src/config       model, yaml-cpp (YAML reader, vehicle file, CLI)
#   auv_docking_estimation  src/estimation   model
#   auv_docking_vision      src/vision       model, config, OpenCV, apriltag
#   auv_docking_kkt         src/kkt          Ipopt (auv_docking_ipopt)
#   auv_docking_mpc         src/mpc          model, estimation, kkt, Ipopt (no YAML)
#   auv_docking_loaders     src/loaders      config, mpc (config/mpc.yaml, scenarios)
#   auv_docking_sim         src/sim          model, config, estimation, vision, ODE, OpenCV,
#                                            nlohmann-json
# ---------------------------------------------------------------------------
file(GLOB MODEL_SRC CONFIGURE_DEPENDS src/model/*.cpp)
add_library(auv_docking_model ${MODEL_SRC})
target_include_directories(auv_docking_model PUBLIC include ${EIGEN3_INCLUDE_DIR})

# The YAML reader, the vehicle file and the command line (needed by the simulator, which has no
# Ipopt).
file(GLOB CONFIG_SRC CONFIGURE_DEPENDS src/config/*.cpp)
add_library(auv_docking_config ${CONFIG_SRC})
target_include_directories(auv_docking_config PUBLIC include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(auv_docking_config PUBLIC auv_docking_model yaml-cpp)

# Estimators on the MPC models: the wrench estimator behind the DS predictor and the offset-free
# MPC's τ̂, and the DS predictors.
file(GLOB ESTIMATION_SRC CONFIGURE_DEPENDS src/estimation/*.cpp)
add_library(auv_docking_estimation ${ESTIMATION_SRC})
target_include_directories(auv_docking_estimation PUBLIC include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(auv_docking_estimation PUBLIC auv_docking_model)

# The KKT solver (docs/kkt_solver.md): SparseLdl and its shim as Ipopt's MA27, which alone needs
# Ipopt's HSL loader.
file(GLOB KKT_SRC CONFIGURE_DEPENDS src/kkt/*.cpp)
add_library(auv_docking_kkt ${KKT_SRC})
target_include_directories(auv_docking_kkt PUBLIC include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(auv_docking_kkt PUBLIC auv_docking_ipopt)
if(AUV_DOCKING_HAVE_HSL_LOADER)
  target_compile_definitions(auv_docking_kkt PRIVATE AUV_DOCKING_HAVE_HSL_LOADER=1)
endif()

file(GLOB MPC_SRC CONFIGURE_DEPENDS src/mpc/*.cpp)
add_library(auv_docking_mpc ${MPC_SRC})
target_include_directories(auv_docking_mpc PUBLIC include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(auv_docking_mpc PUBLIC auv_docking_model auv_docking_estimation
  auv_docking_kkt auv_docking_ipopt)

# The loaders of the MPC's files (config/mpc.yaml, the scenarios), above the MPC whose settings
# they fill.
file(GLOB LOADERS_SRC CONFIGURE_DEPENDS src/loaders/*.cpp)
add_library(auv_docking_loaders ${LOADERS_SRC})
target_include_directories(auv_docking_loaders PUBLIC include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(auv_docking_loaders PUBLIC auv_docking_config auv_docking_mpc)

# The camera's side: the tag layout and camera files, the AprilTag detector, the DS pose from the
# tags' corners (PnP) and its covariance.
file(GLOB VISION_SRC CONFIGURE_DEPENDS src/vision/*.cpp)
add_library(auv_docking_vision ${VISION_SRC})
target_include_directories(auv_docking_vision PUBLIC include ${EIGEN3_INCLUDE_DIR}
  ${OpenCV_INCLUDE_DIRS})
target_link_libraries(auv_docking_vision PUBLIC auv_docking_config auv_docking_model
  PkgConfig::APRILTAG ${OpenCV_LIBS})

file(GLOB SIM_SRC CONFIGURE_DEPENDS src/sim/*.cpp)
if(SIM_SRC)
  add_library(auv_docking_sim ${SIM_SRC})
  target_include_directories(auv_docking_sim PUBLIC include ${EIGEN3_INCLUDE_DIR})
  # nlohmann-json (header-only): the run metrics as JSON (metrics_json.h) for the recorder and tools.
  # The camera renderer draws the tags of auv_docking_vision's layout; the closed loop can localise
  # the DS through the detector and the estimator.
  target_link_libraries(auv_docking_sim PUBLIC auv_docking_model auv_docking_config
    auv_docking_estimation auv_docking_vision PkgConfig::ODE nlohmann_json::nlohmann_json)
endif()

# Command-line tools of the core (demos, benchmarks, in-process campaigns).
file(GLOB TOOL_SRC CONFIGURE_DEPENDS src/tools/*.cpp)
foreach(tool_src ${TOOL_SRC})
  get_filename_component(tool ${tool_src} NAME_WE)
  add_executable(${tool} ${tool_src})
  target_link_libraries(${tool} ${ALLOCATOR_LIBRARY} auv_docking_config auv_docking_model
    nlohmann_json::nlohmann_json)
  target_link_options(${tool} PRIVATE "LINKER:--no-as-needed")  # keep the allocator, used or not
  if(TARGET auv_docking_mpc)
    target_link_libraries(${tool} auv_docking_loaders auv_docking_mpc)
  endif()
  if(TARGET auv_docking_sim)
    target_link_libraries(${tool} auv_docking_sim)
  endif()
endforeach()

# ---------------------------------------------------------------------------
# ROS layer (thin nodes): src/ros/<name>_node.cpp -> executable <name>_node.
# ---------------------------------------------------------------------------
file(GLOB ROS_LIB_SRC CONFIGURE_DEPENDS src/ros/*.cpp)
list(FILTER ROS_LIB_SRC EXCLUDE REGEX ".*_node\\.cpp$")
file(GLOB ROS_NODE_SRC CONFIGURE_DEPENDS src/ros/*_node.cpp)
if(ROS_LIB_SRC)
  add_library(auv_docking_ros ${ROS_LIB_SRC})
  target_include_directories(auv_docking_ros PUBLIC include ${catkin_INCLUDE_DIRS})
  target_link_libraries(auv_docking_ros PUBLIC auv_docking_config auv_docking_model
    nlohmann_json::nlohmann_json ${catkin_LIBRARIES})
  if(TARGET auv_docking_mpc)
    target_link_libraries(auv_docking_ros PUBLIC auv_docking_loaders auv_docking_mpc)
  endif()
  if(TARGET auv_docking_sim)
    target_link_libraries(auv_docking_ros PUBLIC auv_docking_sim)
  endif()
  if(MSG_FILES)
    add_dependencies(auv_docking_ros ${PROJECT_NAME}_generate_messages_cpp)
  endif()
endif()
foreach(node_src ${ROS_NODE_SRC})
  get_filename_component(node ${node_src} NAME_WE)
  add_executable(${node} ${node_src})
  target_include_directories(${node} PRIVATE include ${catkin_INCLUDE_DIRS})
  target_link_libraries(${node} ${ALLOCATOR_LIBRARY} auv_docking_ros ${catkin_LIBRARIES})
  target_link_options(${node} PRIVATE "LINKER:--no-as-needed")
endforeach()

# ---------------------------------------------------------------------------
# Tests: one gtest binary per core folder (test/<part>/*.cpp), rostests in test/ros.
# ---------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  # What a binary needs beyond its folder's library: the tests of the KKT solver and the MPC run
  # it on the OCP of config/mpc.yaml, those of the ROS layer read scenario files.
  set(TEST_LIBS_kkt auv_docking_loaders auv_docking_mpc)
  set(TEST_LIBS_mpc auv_docking_loaders)
  set(TEST_LIBS_ros auv_docking_loaders)
  # test_sim also runs the closed loop with the MPC (test_physical_docking_mpc.cpp).
  set(TEST_LIBS_sim auv_docking_loaders auv_docking_mpc)
  foreach(part model config estimation kkt mpc vision sim ros)
    file(GLOB PART_TESTS CONFIGURE_DEPENDS test/${part}/*.cpp)
    # One shared gtest main (test/test_main.cpp) for every binary.
    list(FILTER PART_TESTS EXCLUDE REGEX ".*/(test_)?main\\.cpp$")
    # test/sim/*_mpc.cpp run MpcController on the ODE plant: built where the MPC library is.
    if(NOT TARGET auv_docking_mpc)
      list(FILTER PART_TESTS EXCLUDE REGEX ".*_mpc\\.cpp$")
    endif()
    if(PART_TESTS AND TARGET auv_docking_${part})
      catkin_add_gtest(test_${part} ${PART_TESTS} test/test_main.cpp
        WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_definitions(test_${part} PRIVATE
        AUV_DOCKING_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
      target_link_libraries(test_${part} auv_docking_${part} ${TEST_LIBS_${part}} auv_docking_config
        auv_docking_model)
    endif()
  endforeach()
  # rostests of the SIL nodes (test/ros/*.test: scenarios, *_param_fail, odometry faults).
  find_package(rostest REQUIRED)
  set(ROS_NODE_TARGETS "")
  foreach(node_src ${ROS_NODE_SRC})
    get_filename_component(node ${node_src} NAME_WE)
    list(APPEND ROS_NODE_TARGETS ${node})
  endforeach()
  file(GLOB ROS_TESTS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS test/ros/*.test)
  foreach(ros_test ${ROS_TESTS})
    add_rostest(${ros_test} DEPENDENCIES ${ROS_NODE_TARGETS})
  endforeach()
  # Tests of the result scripts (test/results/test_*.py: render_results --check on the committed
  # tables, montecarlo --shard/--merge against the unsharded campaign). No ROS graph: rosunit
  # writes the JUnit XML that run_tests collects.
  file(GLOB SCRIPT_TESTS CONFIGURE_DEPENDS test/results/test_*.py)
  foreach(script_test ${SCRIPT_TESTS})
    get_filename_component(script_test_name ${script_test} NAME_WE)
    catkin_run_tests_target(python_unit ${script_test_name} python_unit-${script_test_name}.xml
      COMMAND "${PYTHON_EXECUTABLE} ${script_test} --tool=$<TARGET_FILE:montecarlo> --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/python_unit-${script_test_name}.xml"
      DEPENDENCIES montecarlo)
  endforeach()
endif()

# ---------------------------------------------------------------------------
# KKT solver checks (cmake/ipopt_kkt.cmake, docs/kkt_solver.md), run by scripts/test: the core
# built alone against Ipopt headers without the HSL loader, and the chapter-6 grid with the ldl
# solver against mumps (src/tools/evaluate.cpp --crosscheck).
# ---------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  set(KKT_RESULTS ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME})
  catkin_run_tests_target("kkt" "no_hsl_loader" "kkt-no_hsl_loader.xml"
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/test/build/no_hsl_loader.sh ${KKT_RESULTS}/kkt-no_hsl_loader.xml")
  if(AUV_DOCKING_HAVE_HSL_LOADER AND TARGET evaluate)
    catkin_run_tests_target("kkt" "crosscheck" "kkt-crosscheck.xml"
      COMMAND "$<TARGET_FILE:evaluate> --root ${CMAKE_CURRENT_SOURCE_DIR} --crosscheck --no-write --junit ${KKT_RESULTS}/kkt-crosscheck.xml"
      DEPENDENCIES evaluate)
  endif()
endif()

# ---------------------------------------------------------------------------
# RViz display plugin (FOV pyramids, predicted paths, connectors) and its tests.
# ---------------------------------------------------------------------------
# rviz, like image_transport above, pulls in Debian's ament-based pluginlib (Python3 set at the
# top of this file).
find_package(rviz REQUIRED)
find_package(Qt5 REQUIRED COMPONENTS Widgets)
if(MSG_FILES)
  file(GLOB RVIZ_SRC CONFIGURE_DEPENDS src/rviz/*.cpp)
  file(GLOB RVIZ_HDR CONFIGURE_DEPENDS include/auv_docking/rviz/*.h)
  add_library(auv_docking_rviz_plugin ${RVIZ_SRC} ${RVIZ_HDR})
  set_target_properties(auv_docking_rviz_plugin PROPERTIES AUTOMOC ON)
  target_compile_definitions(auv_docking_rviz_plugin PRIVATE QT_NO_KEYWORDS)
  target_include_directories(auv_docking_rviz_plugin PRIVATE include ${EIGEN3_INCLUDE_DIR}
    ${catkin_INCLUDE_DIRS} ${rviz_INCLUDE_DIRS})
  target_link_libraries(auv_docking_rviz_plugin ${rviz_LIBRARIES} ${catkin_LIBRARIES} Qt5::Widgets)
  add_dependencies(auv_docking_rviz_plugin ${PROJECT_NAME}_generate_messages_cpp)
endif()
if(CATKIN_ENABLE_TESTING AND MSG_FILES)
  file(GLOB RVIZ_TESTS CONFIGURE_DEPENDS test/rviz/*.cpp)
  if(RVIZ_TESTS)
    catkin_add_gtest(test_rviz_geometry ${RVIZ_TESTS} src/rviz/fov_geometry.cpp test/test_main.cpp
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    target_include_directories(test_rviz_geometry PRIVATE include ${catkin_INCLUDE_DIRS})
    target_link_libraries(test_rviz_geometry auv_docking_model ${catkin_LIBRARIES})
    add_dependencies(test_rviz_geometry ${PROJECT_NAME}_generate_messages_cpp)
  endif()
  # RViz under Xvfb: the real plugin drawing a published scene, checked on a screenshot.
  find_package(rostest QUIET)
  if(TARGET auv_docking_rviz_plugin AND rostest_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test/rviz/rviz_screenshot.test)
    add_rostest(test/rviz/rviz_screenshot.test ARGS output_dir:=${CMAKE_BINARY_DIR}/rviz_screenshots
      DEPENDENCIES auv_docking_rviz_plugin)
  endif()
  # scripts/plot_run on synthetic run logs.
  if(rostest_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test/rviz/plot_run.test)
    add_rostest(test/rviz/plot_run.test)
  endif()
endif()

# ---------------------------------------------------------------------------
# Install space: nodes, libraries, headers, launch files, config (with the scenarios), the RViz
# config and the plugin description; catkin installs the messages and package.xml. The launch
# files find the config through $(find auv_docking), i.e. share/auv_docking once installed.
# The tools of src/tools read the source tree (config/, results/) and are not installed.
# ---------------------------------------------------------------------------
# Every library and node target of this file (auv_docking_* libraries, *_node executables), so a
# library added above is installed without a list to keep here.
get_property(AUV_DOCKING_TARGETS DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
set(AUV_DOCKING_INSTALL_LIBS "")
set(AUV_DOCKING_INSTALL_NODES "")
foreach(target ${AUV_DOCKING_TARGETS})
  get_target_property(type ${target} TYPE)
  if(type MATCHES "^(SHARED|STATIC|MODULE)_LIBRARY$" AND target MATCHES "^${PROJECT_NAME}_")
    list(APPEND AUV_DOCKING_INSTALL_LIBS ${target})
  elseif(type STREQUAL "EXECUTABLE" AND target MATCHES "_node$")
    list(APPEND AUV_DOCKING_INSTALL_NODES ${target})
  endif()
endforeach()
install(TARGETS ${AUV_DOCKING_INSTALL_LIBS}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS ${AUV_DOCKING_INSTALL_NODES} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES plugin_description.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------------------
# Tests of the package as delivered (test/install, Python, no ROS master of their own):
# scripts/setup's Debian packages against what the code needs, and a docking run from a fresh
# install space.
# ---------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  foreach(install_test debian_packages install_space)
    set(result ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/${install_test}.xml)
    catkin_run_tests_target(install ${install_test} ${install_test}.xml
      COMMAND "${PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test/install/test_${install_test}.py --build-dir ${CMAKE_BINARY_DIR} --gtest_output=xml:${result}"
      DEPENDENCIES ${AUV_DOCKING_INSTALL_LIBS} ${AUV_DOCKING_INSTALL_NODES})
  endforeach()
endif()
