# The ROS-free core (src/ but the ROS, RViz, simulator, vision and tool folders) and one gtest, built alone against the Ipopt headers
# named by -DIPOPT_INCLUDE_DIR (test/build/no_hsl_loader.sh gives a copy without HSLLoader.h).
# It checks that the package builds and solves without Ipopt's HSL loader (Ipopt >= 3.13).
cmake_minimum_required(VERSION 3.16)
project(auv_docking_no_hsl_loader LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
get_filename_component(PKG ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)

find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED ipopt)
find_package(yaml-cpp REQUIRED)
find_package(GTest REQUIRED)
include(${PKG}/cmake/ipopt_kkt.cmake)

# Every ROS-free library folder of src/ but the simulator (ODE), the camera localization (OpenCV,
# libapriltag: the MPC needs neither) and the tools, as one library.
file(GLOB CORE_DIRS LIST_DIRECTORIES true ${PKG}/src/*)
set(CORE_SRC "")
foreach(dir ${CORE_DIRS})
  get_filename_component(part ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT part MATCHES "^(ros|rviz|sim|tools|vision)$")
    file(GLOB part_src ${dir}/*.cpp)
    list(APPEND CORE_SRC ${part_src})
  endif()
endforeach()
add_library(core_mpc ${CORE_SRC})
target_include_directories(core_mpc PUBLIC ${PKG}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(core_mpc PUBLIC yaml-cpp auv_docking_ipopt)
if(AUV_DOCKING_HAVE_HSL_LOADER)
  target_compile_definitions(core_mpc PRIVATE AUV_DOCKING_HAVE_HSL_LOADER=1)
endif()

add_executable(test_kkt_solver_choice ${PKG}/test/mpc/test_kkt_solver_choice.cpp ${PKG}/test/test_main.cpp)
target_link_libraries(test_kkt_solver_choice core_mpc GTest::GTest pthread)
target_compile_definitions(test_kkt_solver_choice PRIVATE AUV_DOCKING_SOURCE_DIR="${PKG}")
if(NOT AUV_DOCKING_HAVE_HSL_LOADER)
  target_compile_definitions(test_kkt_solver_choice PRIVATE AUV_DOCKING_EXPECT_NO_HSL_LOADER=1)
endif()
