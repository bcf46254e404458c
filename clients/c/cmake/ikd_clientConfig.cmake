# find_package(ikd_client): the ikd C client (libikd_client) and its header-only C++ wrapper.
#   ikd_client::ikd_client         the shared library, C header ikd_client.h
#   ikd_client::ikd_client_static  the static library (with the system libraries it needs)
#   ikd_client::cpp                the C++17 wrapper ikd/client.hpp over the shared library
# Installed by clients/c/install.sh into <prefix>/lib/cmake/ikd_client; every path is found
# from this file's place, so an installed prefix can be moved.
get_filename_component(_ikd_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
set(ikd_client_INCLUDE_DIRS "${_ikd_prefix}/include")

if(NOT TARGET ikd_client::ikd_client)
    add_library(ikd_client::ikd_client SHARED IMPORTED)
    set_target_properties(ikd_client::ikd_client PROPERTIES
        IMPORTED_LOCATION "${_ikd_prefix}/lib/libikd_client.so"
        IMPORTED_SONAME "libikd_client.so"
        INTERFACE_INCLUDE_DIRECTORIES "${ikd_client_INCLUDE_DIRS}")

    find_package(Threads REQUIRED)
    add_library(ikd_client::ikd_client_static STATIC IMPORTED)
    set_target_properties(ikd_client::ikd_client_static PROPERTIES
        IMPORTED_LOCATION "${_ikd_prefix}/lib/libikd_client.a"
        INTERFACE_INCLUDE_DIRECTORIES "${ikd_client_INCLUDE_DIRS}"
        # What Rust's standard library needs from the system (rustc --print native-static-libs).
        INTERFACE_LINK_LIBRARIES "Threads::Threads;gcc_s;util;rt;m;dl")

    add_library(ikd_client::cpp INTERFACE IMPORTED)
    set_target_properties(ikd_client::cpp PROPERTIES
        INTERFACE_LINK_LIBRARIES ikd_client::ikd_client
        INTERFACE_COMPILE_FEATURES cxx_std_17)
endif()
set(ikd_client_FOUND TRUE)
unset(_ikd_prefix)
