# An out-of-tree project on the installed asyncrl: Gymnasium's Pendulum-v1 as a plugin for
# the asyncrl command and as a program that trains it through the library.
#
#   cmake -S examples/custom_env -B build-example -DCMAKE_PREFIX_PATH=/where/asyncrl/is/installed
#   cmake --build build-example && ctest --test-dir build-example
#   asyncrl check-env Pendulum-v1 --plugin build-example/libpendulum.so
#   asyncrl train examples/custom_env/pendulum_a3c.yaml --plugin build-example/libpendulum.so
cmake_minimum_required(VERSION 3.25)
project(asyncrl_custom_env LANGUAGES CXX)

find_package(asyncrl 0.1 REQUIRED)

# the plugin: headers only (asyncrl::plugin), its asyncrl symbols come from the executable
add_library(pendulum MODULE pendulum.cc plugin.cc)
target_link_libraries(pendulum PRIVATE asyncrl::plugin)

# a program and the dynamics test: the library itself (asyncrl::asyncrl)
add_executable(train_pendulum train_pendulum.cc pendulum.cc)
target_link_libraries(train_pendulum PRIVATE asyncrl::asyncrl)
add_executable(pendulum_test pendulum_test.cc pendulum.cc)
target_link_libraries(pendulum_test PRIVATE asyncrl::asyncrl)

enable_testing()
add_test(NAME pendulum_dynamics COMMAND pendulum_test)
