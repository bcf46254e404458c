# The C and C++ clients' tests, built as a user's project is: against an installed
# libikd_client found with find_package(ikd_client) (clients/cpp/run-tests.sh installs one
# into a temporary prefix and passes it as CMAKE_PREFIX_PATH).
cmake_minimum_required(VERSION 3.16)
project(ikd_client_tests C CXX)

find_package(ikd_client 0.1 REQUIRED)

add_library(test_support STATIC support.c)
target_link_libraries(test_support PUBLIC ikd_client::ikd_client)
target_compile_options(test_support PRIVATE -Wall -Wextra -Werror)

add_executable(c_client_test c_client_test.c)
target_link_libraries(c_client_test PRIVATE test_support m)
set_target_properties(c_client_test PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(c_client_test PRIVATE -Wall -Wextra -Werror -pedantic)

# The same C test linked with the static library.
add_executable(c_client_test_static c_client_test.c support.c)
target_link_libraries(c_client_test_static PRIVATE ikd_client::ikd_client_static m)
set_target_properties(c_client_test_static PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)

add_executable(cpp_client_test cpp_client_test.cpp)
target_link_libraries(cpp_client_test PRIVATE test_support ikd_client::cpp)
target_compile_options(cpp_client_test PRIVATE -Wall -Wextra -Werror -pedantic -fno-exceptions)
