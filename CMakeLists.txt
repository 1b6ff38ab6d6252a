cmake_minimum_required(VERSION 3.25)
project(asyncrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ASYNCRL_NATIVE "Compile with -march=native" ON)
option(ASYNCRL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ASYNCRL_BUILD_BENCH "Build the Google Benchmark binaries" ON)
set(ASYNCRL_SANITIZE "" CACHE STRING "Sanitizer build: address, undefined or thread (empty: none)")
set_property(CACHE ASYNCRL_SANITIZE PROPERTY STRINGS "" address undefined thread)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(box2d 2.4 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)    # CRC-32 of checkpoint sections, zlib-compressed sections
find_package(zstd REQUIRED)    # zstd-compressed checkpoint sections (replays)

# MPI (issue 21, docs/DISTRIBUTED.md): optional. On when OpenMPI's C++ bindings are found;
# without it `asyncrl` is the single-process trainer it always was.
option(ASYNCRL_WITH_MPI "Build the multi-process (MPI) trainer when MPI is found" ON)
if(ASYNCRL_WITH_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    message(STATUS "asyncrl: MPI ${MPI_CXX_VERSION} found: multi-process training on")
  else()
    message(STATUS "asyncrl: MPI not found: multi-process training off (apt install libopenmpi-dev openmpi-bin)")
    set(ASYNCRL_WITH_MPI OFF)
  endif()
endif()

# warnings and optimisation flags for our own targets only
add_library(asyncrl_flags INTERFACE)
# -fno-math-errno: nothing reads errno after math calls, and it lets sqrt vectorise (the
# shared-RMSProp apply kernel)
target_compile_options(asyncrl_flags INTERFACE -Wall -Wextra -Wpedantic -fno-math-errno
  $<$<CONFIG:Release>:-O3>)
if(ASYNCRL_NATIVE)
  target_compile_options(asyncrl_flags INTERFACE -march=native)
endif()
# Eigen's own threading stays off: worker threads are the parallelism.
target_compile_definitions(asyncrl_flags INTERFACE EIGEN_DONT_PARALLELIZE)
if(ASYNCRL_SANITIZE)
  if(NOT ASYNCRL_SANITIZE MATCHES "^(address|undefined|thread)$")
    message(FATAL_ERROR "ASYNCRL_SANITIZE must be address, undefined or thread, not '${ASYNCRL_SANITIZE}'")
  endif()
  target_compile_options(asyncrl_flags INTERFACE -fsanitize=${ASYNCRL_SANITIZE} -fno-omit-frame-pointer -g)
  target_link_options(asyncrl_flags INTERFACE -fsanitize=${ASYNCRL_SANITIZE})
  target_compile_definitions(asyncrl_flags INTERFACE ASYNCRL_SANITIZE_${ASYNCRL_SANITIZE}=1)
endif()

# provenance of the build (include/asyncrl/util/build_info.h): version, git commit and
# dirty flag, compiler and the flags our targets compile with, written into a header at
# configure time and refreshed before every build (a new commit needs no reconfigure);
# the header changes only when its content does, and only src/util/build_info.cc includes it
find_package(Git QUIET)
string(TOUPPER "${CMAKE_BUILD_TYPE}" asyncrl_build_type)
set(ASYNCRL_BUILD_STAMP ${PROJECT_BINARY_DIR}/generated/asyncrl_build_stamp.h)
set(asyncrl_base_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${asyncrl_build_type}} -std=c++${CMAKE_CXX_STANDARD}")
get_target_property(asyncrl_own_flags asyncrl_flags INTERFACE_COMPILE_OPTIONS)
# configure time: the $<CONFIG:...> conditions resolved by hand (single-config generators)
string(REGEX REPLACE "\\$<\\$<CONFIG:${CMAKE_BUILD_TYPE}>:([^>]*)>" "\\1" asyncrl_own_flags "${asyncrl_own_flags}")
string(GENEX_STRIP "${asyncrl_own_flags}" asyncrl_own_flags)
string(REPLACE ";" " " asyncrl_own_flags "${asyncrl_own_flags}")
set(asyncrl_stamp_args -DOUT=${ASYNCRL_BUILD_STAMP} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
  "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}" -DGIT=${GIT_EXECUTABLE})
execute_process(COMMAND ${CMAKE_COMMAND} ${asyncrl_stamp_args} "-DFLAGS=${asyncrl_base_flags} ${asyncrl_own_flags}"
  -P ${PROJECT_SOURCE_DIR}/cmake/BuildInfo.cmake COMMAND_ERROR_IS_FATAL ANY)
# build time: the same, with the flags as the generator resolves them
add_custom_target(asyncrl_build_info
  COMMAND ${CMAKE_COMMAND} ${asyncrl_stamp_args}
    "-DFLAGS=${asyncrl_base_flags} $<JOIN:$<TARGET_PROPERTY:asyncrl_flags,INTERFACE_COMPILE_OPTIONS>, >"
    -P ${PROJECT_SOURCE_DIR}/cmake/BuildInfo.cmake
  BYPRODUCTS ${ASYNCRL_BUILD_STAMP}
  COMMENT "provenance: ${ASYNCRL_BUILD_STAMP}"
  VERBATIM)
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/util/build_info.cc PROPERTIES
  INCLUDE_DIRECTORIES ${PROJECT_BINARY_DIR}/generated)
# asyncrl/version.h: the version plugins are checked against (include/asyncrl/env/plugin.h)
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/asyncrl/version.h @ONLY)

# the library: everything but main. Each area (src/<area>/) is an object library, so a
# test binary of one area builds and links only that area and the areas below it.
set(ASYNCRL_AREAS util nn optim env replay algo io runtime cli)
set(ASYNCRL_AREA_OBJECTS)
set(ASYNCRL_PRESENT_AREAS)
foreach(area ${ASYNCRL_AREAS})
  file(GLOB area_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${area}/*.cc)
  list(REMOVE_ITEM area_sources ${PROJECT_SOURCE_DIR}/src/cli/main.cc)
  if(NOT area_sources)
    continue()
  endif()
  add_library(asyncrl_obj_${area} OBJECT ${area_sources})
  target_include_directories(asyncrl_obj_${area} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
  target_link_libraries(asyncrl_obj_${area} PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads yaml-cpp box2d::box2d
    nlohmann_json::nlohmann_json CLI11::CLI11 ZLIB::ZLIB zstd::libzstd_shared ${CMAKE_DL_LIBS} asyncrl_flags)
  target_compile_definitions(asyncrl_obj_${area} PRIVATE ASYNCRL_VERSION="${PROJECT_VERSION}")
  set_target_properties(asyncrl_obj_${area} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  list(APPEND ASYNCRL_AREA_OBJECTS $<TARGET_OBJECTS:asyncrl_obj_${area}>)
  list(APPEND ASYNCRL_PRESENT_AREAS ${area})
endforeach()
if(ASYNCRL_WITH_MPI)
  target_link_libraries(asyncrl_obj_runtime PUBLIC MPI::MPI_CXX)
  target_compile_definitions(asyncrl_obj_runtime PUBLIC ASYNCRL_WITH_MPI=1)
endif()
add_library(asyncrl STATIC ${ASYNCRL_AREA_OBJECTS})
if(ASYNCRL_WITH_MPI)
  target_link_libraries(asyncrl PUBLIC MPI::MPI_CXX)
endif()
add_dependencies(asyncrl_obj_util asyncrl_build_info)
add_library(asyncrl::asyncrl ALIAS asyncrl)
target_include_directories(asyncrl PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# CLI11 is private to src/cli (no public header uses it): consumers do not need it
target_link_libraries(asyncrl PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Threads::Threads yaml-cpp box2d::box2d
  nlohmann_json::nlohmann_json ZLIB::ZLIB zstd::libzstd_shared ${CMAKE_DL_LIBS})
target_compile_definitions(asyncrl PUBLIC EIGEN_DONT_PARALLELIZE)
# what a consumer compiling the public headers needs: C++20, and the -march the library was
# built with (Eigen's alignment, hence the layout of its types, depends on it)
target_compile_features(asyncrl PUBLIC cxx_std_20)
if(ASYNCRL_NATIVE)
  target_compile_options(asyncrl INTERFACE -march=native)
endif()
if(ASYNCRL_SANITIZE)
  target_link_options(asyncrl INTERFACE $<BUILD_INTERFACE:-fsanitize=${ASYNCRL_SANITIZE}>)
endif()

# which areas a test binary of an area needs (the arrows of DESIGN.md); others link all
set(ASYNCRL_DEPS_util util)
set(ASYNCRL_DEPS_nn util nn)
set(ASYNCRL_DEPS_env util env)
set(ASYNCRL_DEPS_optim util optim)
set(ASYNCRL_DEPS_io util io)
set(ASYNCRL_DEPS_replay util nn replay)

# asyncrl::plugin: what an env plugin (a MODULE library, include/asyncrl/env/plugin.h)
# builds with: the headers and what they include, no asyncrl library. The plugin's
# asyncrl symbols resolve against the executable that loads it.
add_library(asyncrl_plugin INTERFACE)
set_target_properties(asyncrl_plugin PROPERTIES EXPORT_NAME plugin)
add_library(asyncrl::plugin ALIAS asyncrl_plugin)
target_include_directories(asyncrl_plugin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(asyncrl_plugin INTERFACE Eigen3::Eigen ${OpenCV_LIBS})
target_compile_definitions(asyncrl_plugin INTERFACE EIGEN_DONT_PARALLELIZE)
target_compile_features(asyncrl_plugin INTERFACE cxx_std_20)
if(ASYNCRL_NATIVE)
  target_compile_options(asyncrl_plugin INTERFACE -march=native)
endif()

add_executable(asyncrl_cli src/cli/main.cc)
set_target_properties(asyncrl_cli PROPERTIES OUTPUT_NAME asyncrl)
# the whole library, its symbols exported: plugins link against the executable
set_target_properties(asyncrl_cli PROPERTIES ENABLE_EXPORTS ON)
target_link_libraries(asyncrl_cli PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,asyncrl>" asyncrl_flags)

# tests: one binary per area folder (tests/<area>/*_test.cc), each test case registered with CTest
if(ASYNCRL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # env plugins the CLI tests load: tests/env/plugins/<name>.cc -> test_plugins/<name>.so,
  # and the worked example's Pendulum-v1 -> test_plugins/pendulum.so
  set(ASYNCRL_TEST_PLUGINS)
  file(GLOB plugin_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/env/plugins/*.cc)
  foreach(src ${plugin_sources})
    get_filename_component(name ${src} NAME_WE)
    add_library(test_plugin_${name} MODULE ${src})
    list(APPEND ASYNCRL_TEST_PLUGINS test_plugin_${name})
  endforeach()
  add_library(test_plugin_pendulum MODULE examples/custom_env/pendulum.cc examples/custom_env/plugin.cc)
  list(APPEND ASYNCRL_TEST_PLUGINS test_plugin_pendulum)
  foreach(plugin ${ASYNCRL_TEST_PLUGINS})
    string(REPLACE "test_plugin_" "" name ${plugin})
    target_link_libraries(${plugin} PRIVATE asyncrl_plugin asyncrl_flags)
    set_target_properties(${plugin} PROPERTIES PREFIX "" OUTPUT_NAME ${name}
      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/test_plugins)
  endforeach()

  file(GLOB ASYNCRL_TEST_AREAS LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/tests/*)
  foreach(area_dir ${ASYNCRL_TEST_AREAS})
    if(NOT IS_DIRECTORY ${area_dir})
      continue()
    endif()
    get_filename_component(area ${area_dir} NAME)
    file(GLOB area_sources CONFIGURE_DEPENDS ${area_dir}/*_test.cc ${area_dir}/*_util.cc)
    if(NOT area_sources)
      continue()
    endif()
    add_executable(test_${area} ${area_sources})
    target_include_directories(test_${area} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    if(DEFINED ASYNCRL_DEPS_${area})
      set(test_objects)
      foreach(dep ${ASYNCRL_DEPS_${area}})
        if(dep IN_LIST ASYNCRL_PRESENT_AREAS)
          list(APPEND test_objects asyncrl_obj_${dep})
        endif()
      endforeach()
      target_link_libraries(test_${area} PRIVATE ${test_objects})
    else()
      target_link_libraries(test_${area} PRIVATE asyncrl)
    endif()
    target_link_libraries(test_${area} PRIVATE asyncrl_flags GTest::gtest GTest::gtest_main yaml-cpp)
    target_compile_definitions(test_${area} PRIVATE
      ASYNCRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ASYNCRL_CLI_PATH="$<TARGET_FILE:asyncrl_cli>")
    if(NOT DEFINED ASYNCRL_DEPS_${area})
      add_dependencies(test_${area} asyncrl_cli)
    endif()
    if(area STREQUAL "cli")
      add_dependencies(test_cli ${ASYNCRL_TEST_PLUGINS})
      target_compile_definitions(test_cli PRIVATE ASYNCRL_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/test_plugins")
    endif()
    # TIMEOUT: a hang fails in minutes instead of holding the suite
    gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${area} TIMEOUT 300)
  endforeach()
endif()

if(ASYNCRL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB ASYNCRL_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*_bench.cc)
  foreach(src ${ASYNCRL_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE asyncrl asyncrl_flags benchmark::benchmark)
  endforeach()
endif()

# install: library, headers, CMake package config (find_package(asyncrl) -> asyncrl::asyncrl)
install(TARGETS asyncrl asyncrl_plugin asyncrl_cli EXPORT asyncrlTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/asyncrl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/asyncrl/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/asyncrl)
# share/asyncrl: the shipped configs, and the plotting scripts an installed `asyncrl report`
# and `asyncrl scale` find beside bin/ (src/runtime/python.cc FindScript)
install(DIRECTORY configs DESTINATION ${CMAKE_INSTALL_DATADIR}/asyncrl)
install(PROGRAMS scripts/plot_run.py scripts/plot_scale.py DESTINATION ${CMAKE_INSTALL_DATADIR}/asyncrl)
install(FILES LICENSE CHANGELOG.md README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/asyncrl)
install(EXPORT asyncrlTargets NAMESPACE asyncrl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asyncrl)
configure_package_config_file(cmake/asyncrlConfig.cmake.in
  ${PROJECT_BINARY_DIR}/asyncrlConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asyncrl)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/asyncrlConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)  # 0.x: only the same minor version is compatible
install(FILES ${PROJECT_BINARY_DIR}/asyncrlConfig.cmake ${PROJECT_BINARY_DIR}/asyncrlConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/asyncrl)

# multi-process tests (issue 21, label mpi): mpirun over shared memory and over TCP on
# loopback, each case with a hard timeout (tests/mpi/mpi_case.sh); off without MPI
if(ASYNCRL_BUILD_TESTS AND ASYNCRL_WITH_MPI)
  find_program(ASYNCRL_MPIRUN NAMES mpirun mpiexec)
  add_executable(test_mpi_ps_arith tests/mpi/ps_arith.cc)
  target_link_libraries(test_mpi_ps_arith PRIVATE asyncrl asyncrl_flags MPI::MPI_CXX)
  if(ASYNCRL_MPIRUN)
    set(mpi_case ${PROJECT_SOURCE_DIR}/tests/mpi/mpi_case.sh)
    foreach(transport shm tcp)
      foreach(case ps_arith_np2 ps_arith_np3 a3c_solve_np2 dqn_solve_np2 acer_solve_np2 resume_np2_np3 kill_rank mismatch)
        add_test(NAME mpi.${transport}.${case}
          COMMAND ${mpi_case} ${ASYNCRL_MPIRUN} $<TARGET_FILE:asyncrl_cli> $<TARGET_FILE:test_mpi_ps_arith>
            ${transport} ${case} ${PROJECT_BINARY_DIR}/mpi_scratch/${transport}.${case})
        set_tests_properties(mpi.${transport}.${case} PROPERTIES LABELS mpi TIMEOUT 180 RUN_SERIAL ON)
      endforeach()
    endforeach()
    add_dependencies(test_mpi_ps_arith asyncrl_cli)
  endif()
endif()
