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
# the installed package's asyncrlConfig.cmake finds MPI too when the library links it
set(ASYNCRL_MPI_DEPENDENCY "")
if(ASYNCRL_WITH_MPI)
  set(ASYNCRL_MPI_DEPENDENCY "find_dependency(MPI COMPONENTS CXX)")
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
# MinAtar (src/env/minatar/): the games are listed one by one; a game's registration is one
# row of Games() in src/env/minatar/minatar_env.cc
target_sources(asyncrl_obj_env PRIVATE
  ${PROJECT_SOURCE_DIR}/src/env/minatar/minatar_env.cc
  ${PROJECT_SOURCE_DIR}/src/env/minatar/asterix.cc
  ${PROJECT_SOURCE_DIR}/src/env/minatar/breakout.cc
  ${PROJECT_SOURCE_DIR}/src/env/minatar/freeway.cc
  ${PROJECT_SOURCE_DIR}/src/env/minatar/seaquest.cc
  ${PROJECT_SOURCE_DIR}/src/env/minatar/space_invaders.cc)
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

# The Arcade Learning Environment (include/asyncrl/env/ale.h): AUTO builds the adapter when
# find_package(ale) finds an install (CMAKE_PREFIX_PATH; scripts/build_ale.sh makes one in
# build/ale-prefix), ON requires it, OFF leaves it out. Without it src/env/ale/ale_off.cc
# answers ALE ids and ROM paths with one line.
set(ASYNCRL_WITH_ALE AUTO CACHE STRING "Build the ALE adapter: AUTO (when find_package(ale) succeeds), ON or OFF")
set_property(CACHE ASYNCRL_WITH_ALE PROPERTY STRINGS AUTO ON OFF)
set(ASYNCRL_HAVE_ALE OFF)
set(ASYNCRL_ALE_DEPENDENCY "")
if(ASYNCRL_WITH_ALE STREQUAL "ON")
  find_package(ale CONFIG REQUIRED)
elseif(ASYNCRL_WITH_ALE STREQUAL "AUTO")
  find_package(ale CONFIG QUIET)
endif()
if(NOT ASYNCRL_WITH_ALE STREQUAL "OFF" AND TARGET ale::ale-lib)
  set(ASYNCRL_HAVE_ALE ON)
  target_sources(asyncrl_obj_env PRIVATE ${PROJECT_SOURCE_DIR}/src/env/ale/ale_env.cc)
  target_link_libraries(asyncrl_obj_env PUBLIC ale::ale-lib)
  # the installed headers include each other as "ale/...": their folder's parent too
  get_target_property(asyncrl_ale_includes ale::ale INTERFACE_INCLUDE_DIRECTORIES)
  foreach(dir ${asyncrl_ale_includes})
    get_filename_component(parent "${dir}" DIRECTORY)
    target_include_directories(asyncrl_obj_env SYSTEM PUBLIC "${parent}")
  endforeach()
  target_link_libraries(asyncrl PUBLIC ale::ale-lib)
  set(ASYNCRL_ALE_DEPENDENCY "find_dependency(ale CONFIG HINTS \"${ale_DIR}\")")
  # the ROMs the ALE tests run on: build_ale.sh copies the ALE's tetris.bin beside the install
  get_filename_component(asyncrl_ale_prefix "${ale_DIR}/../../.." ABSOLUTE)
  set(ASYNCRL_ALE_TEST_ROMS "${asyncrl_ale_prefix}/roms" CACHE PATH "Folder of tetris.bin for the ALE tests")
  message(STATUS "ALE adapter: on (ale ${ale_VERSION} from ${ale_DIR})")
else()
  target_sources(asyncrl_obj_env PRIVATE ${PROJECT_SOURCE_DIR}/src/env/ale/ale_off.cc)
  message(STATUS "ALE adapter: off (ASYNCRL_WITH_ALE=${ASYNCRL_WITH_ALE}; no find_package(ale): run scripts/build_ale.sh and add build/ale-prefix to CMAKE_PREFIX_PATH)")
endif()

# which areas a test binary of an area needs (the arrows of DESIGN.md); others link all
set(ASYNCRL_DEPS_util util)
set(ASYNCRL_DEPS_nn util nn)
set(ASYNCRL_DEPS_env util env)
set(ASYNCRL_DEPS_optim util optim)
set(ASYNCRL_DEPS_io util io)
set(ASYNCRL_DEPS_replay util nn replay)
set(ASYNCRL_DEPS_python util)  # tests/python: the step pool only (python/src/step_pool.cc)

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
    if(NOT ASYNCRL_HAVE_ALE)
      list(FILTER area_sources EXCLUDE REGEX "/ale[a-z_]*_test\\.cc$")  # the ALE tests need the ALE
    endif()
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
    if(ASYNCRL_HAVE_ALE)
      target_compile_definitions(test_${area} PRIVATE ASYNCRL_ALE_TEST_ROMS="${ASYNCRL_ALE_TEST_ROMS}")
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

# --- Python module (issue 19): asyncrl._core from python/src/, the package from python/asyncrl/ ---
# tests/python/step_pool_test.cc (test_python, label python) tests the vector env's thread
# pool, which needs no Python: it builds whether or not the module does
if(TARGET test_python)
  target_sources(test_python PRIVATE ${PROJECT_SOURCE_DIR}/python/src/step_pool.cc)
  target_include_directories(test_python PRIVATE ${PROJECT_SOURCE_DIR}/python/src)
endif()
# On when Python 3 (Debian's /usr/bin/python3 unless Python3_EXECUTABLE says otherwise) and
# pybind11 (pybind11-dev) are found. The build leaves an importable package in
# build/python/asyncrl (PYTHONPATH=build/python); `cmake --install build --component python`
# puts it into ASYNCRL_PYTHON_INSTALL_DIR (relative: under the install prefix).
option(ASYNCRL_WITH_PYTHON "Build the Python module asyncrl (needs pybind11-dev and python3-dev)" ON)
if(ASYNCRL_WITH_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the asyncrl module is built for")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "asyncrl Python module: off (Python 3 development files or pybind11 not found; install python3-dev pybind11-dev)")
    set(ASYNCRL_WITH_PYTHON OFF)
  endif()
endif()
if(ASYNCRL_WITH_PYTHON)
  message(STATUS "asyncrl Python module: on (${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
  file(GLOB asyncrl_python_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/src/*.cc)
  file(GLOB asyncrl_python_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/asyncrl/*.py)
  set(ASYNCRL_PYTHON_DIR ${PROJECT_BINARY_DIR}/python)
  pybind11_add_module(asyncrl_python MODULE NO_EXTRAS ${asyncrl_python_sources})
  set_target_properties(asyncrl_python PROPERTIES OUTPUT_NAME _core
    LIBRARY_OUTPUT_DIRECTORY ${ASYNCRL_PYTHON_DIR}/asyncrl)
  target_include_directories(asyncrl_python PRIVATE ${PROJECT_SOURCE_DIR}/python/src)
  # the whole library, its symbols exported, and the package loads _core RTLD_GLOBAL: C++ env
  # plugins (env.plugins) resolve their asyncrl symbols against it, as against the CLI
  target_link_libraries(asyncrl_python PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,asyncrl>" asyncrl_flags)
  # the pure-Python files beside _core.so, so that build/python is an importable package
  set(asyncrl_python_copies)
  foreach(py ${asyncrl_python_files})
    get_filename_component(name ${py} NAME)
    add_custom_command(OUTPUT ${ASYNCRL_PYTHON_DIR}/asyncrl/${name}
      COMMAND ${CMAKE_COMMAND} -E copy_if_different ${py} ${ASYNCRL_PYTHON_DIR}/asyncrl/${name}
      DEPENDS ${py} VERBATIM)
    list(APPEND asyncrl_python_copies ${ASYNCRL_PYTHON_DIR}/asyncrl/${name})
  endforeach()
  add_custom_target(asyncrl_python_files ALL DEPENDS ${asyncrl_python_copies})
  add_dependencies(asyncrl_python asyncrl_python_files)
  # where the interpreter looks for packages, relative to a prefix: lib/python3.11/dist-packages
  # on Debian (/usr/local/lib/python3.11/dist-packages is on its sys.path), site-packages elsewhere
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
    "import sysconfig, os; p = sysconfig.get_path('platlib'); print(os.path.basename(p))"
    OUTPUT_VARIABLE asyncrl_site_name OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT asyncrl_site_name STREQUAL "dist-packages")
    set(asyncrl_site_name site-packages)
  endif()
  set(ASYNCRL_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${asyncrl_site_name}" CACHE STRING
    "where cmake --install puts the asyncrl Python package (relative: under CMAKE_INSTALL_PREFIX)")
  install(TARGETS asyncrl_python LIBRARY DESTINATION ${ASYNCRL_PYTHON_INSTALL_DIR}/asyncrl COMPONENT python)
  install(FILES ${asyncrl_python_files} DESTINATION ${ASYNCRL_PYTHON_INSTALL_DIR}/asyncrl COMPONENT python)
  # the plot scripts the runs call (curves.png, scale.png), found through ASYNCRL_SCRIPTS_DIR
  install(FILES scripts/plot_run.py scripts/plot_scale.py
    DESTINATION ${ASYNCRL_PYTHON_INSTALL_DIR}/asyncrl/scripts COMPONENT python)
  # the pytest suite (tests/python), label python; needs python3-pytest
  if(ASYNCRL_BUILD_TESTS)
    execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy" RESULT_VARIABLE asyncrl_no_pytest
      OUTPUT_QUIET ERROR_QUIET)
    if(asyncrl_no_pytest)
      message(STATUS "asyncrl Python tests: off (${Python3_EXECUTABLE} lacks pytest or numpy)")
    else()
      add_test(NAME python.pytest
        COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python
        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      set_tests_properties(python.pytest PROPERTIES LABELS python TIMEOUT 300
        ENVIRONMENT "PYTHONPATH=${ASYNCRL_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;ASYNCRL_BUILD_DIR=${PROJECT_BINARY_DIR};ASYNCRL_CLI=$<TARGET_FILE:asyncrl_cli>")
    endif()
  endif()
endif()
# the benchmark scripts' own logic (tests/scripts: resumable tables, bad arguments), label
# scripts; needs only a python3 with pytest, not the module
if(ASYNCRL_BUILD_TESTS)
  find_program(ASYNCRL_SCRIPTS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(ASYNCRL_SCRIPTS_PYTHON)
    execute_process(COMMAND ${ASYNCRL_SCRIPTS_PYTHON} -c "import pytest" RESULT_VARIABLE asyncrl_no_script_pytest
      OUTPUT_QUIET ERROR_QUIET)
  endif()
  if(NOT ASYNCRL_SCRIPTS_PYTHON OR asyncrl_no_script_pytest)
    message(STATUS "asyncrl script tests: off (no /usr/bin/python3 with pytest)")
  else()
    add_test(NAME scripts.pytest
      COMMAND ${ASYNCRL_SCRIPTS_PYTHON} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/scripts
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(scripts.pytest PROPERTIES LABELS scripts TIMEOUT 300 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()
# multi-process tests (issue 21, label mpi): mpirun over shared memory and over TCP on
# loopback, each case with a hard timeout (tests/mpi/mpi_case.sh); off without MPI
if(ASYNCRL_BUILD_TESTS AND ASYNCRL_WITH_MPI)
  find_program(ASYNCRL_MPIRUN NAMES mpirun mpiexec)
  add_executable(test_mpi_ps_arith tests/mpi/ps_arith.cc)
  target_link_libraries(test_mpi_ps_arith PRIVATE asyncrl asyncrl_flags MPI::MPI_CXX)
  if(ASYNCRL_MPIRUN)
    set(mpi_case ${PROJECT_SOURCE_DIR}/tests/mpi/mpi_case.sh)
    foreach(transport shm tcp)
      foreach(case ps_arith_np2 ps_arith_np3 a3c_solve_np2 dqn_solve_np2 acer_solve_np2 resume_np2_np3 kill_rank mismatch
                   scale_ranks)
        add_test(NAME mpi.${transport}.${case}
          COMMAND ${mpi_case} ${ASYNCRL_MPIRUN} $<TARGET_FILE:asyncrl_cli> $<TARGET_FILE:test_mpi_ps_arith>
            ${transport} ${case} ${PROJECT_BINARY_DIR}/mpi_scratch/${transport}.${case})
        set_tests_properties(mpi.${transport}.${case} PROPERTIES LABELS mpi TIMEOUT 180 RUN_SERIAL ON)
      endforeach()
    endforeach()
    add_dependencies(test_mpi_ps_arith asyncrl_cli)
  endif()
endif()
