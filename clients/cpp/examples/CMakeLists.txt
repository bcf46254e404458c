# Examples of the C++ client, built as any project using it: against an installed
# libikd_client (clients/c/install.sh --prefix DIR; then cmake -DCMAKE_PREFIX_PATH=DIR).
cmake_minimum_required(VERSION 3.16)
project(ikd_client_examples CXX)

find_package(ikd_client 0.1 REQUIRED)

foreach(example latency teleop)
    add_executable(${example} ${example}.cpp)
    target_link_libraries(${example} PRIVATE ikd_client::cpp)
    target_compile_options(${example} PRIVATE -Wall -Wextra -Werror -pedantic)
endforeach()
