cmake_minimum_required(VERSION 3.18)
project(rodlab VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RL_NATIVE "Compile for this machine's CPU (-march=native)" ON)
option(RL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter)
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")
if(RL_NATIVE)
  add_compile_options(-march=native)
endif()
if(RL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_definitions(_POSIX_C_SOURCE=200809L)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
find_library(READLINE_LIB readline REQUIRED)

# Version and git revision, recorded in every output file; the revision is
# read at every build, not only at configure time.
add_custom_target(rl_version
  COMMAND ${CMAKE_COMMAND} -DSRC_DIR=${CMAKE_SOURCE_DIR}
          -DDST=${CMAKE_BINARY_DIR}/generated/version.h
          -DPROJECT_VERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/version.h
  COMMENT "Recording the git revision")

# The model: kernels, rod mechanics, stepping, output. No Lua.
file(GLOB RL_CORE_SOURCES CONFIGURE_DEPENDS
  src/kernel/*.c src/rod/*.c src/step/*.c src/io/*.c)
add_library(rodlab_core STATIC ${RL_CORE_SOURCES})
target_include_directories(rodlab_core PUBLIC src ${CMAKE_BINARY_DIR}/generated ${HDF5_INCLUDE_DIRS})
target_link_libraries(rodlab_core PUBLIC ${HDF5_C_LIBRARIES} Threads::Threads m)
add_dependencies(rodlab_core rl_version)

# The Lua 5.4 binding: one file per object.
file(GLOB RL_LUA_SOURCES CONFIGURE_DEPENDS src/lua/*.c)
add_library(rodlab_lua STATIC ${RL_LUA_SOURCES})
target_link_libraries(rodlab_lua PUBLIC rodlab_core PkgConfig::LUA)
target_compile_definitions(rodlab_lua PRIVATE RL_LUA_DIR="${CMAKE_SOURCE_DIR}/lua")

file(GLOB RL_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.c)
add_executable(rodlab ${RL_CLI_SOURCES})
target_link_libraries(rodlab PRIVATE rodlab_lua ${READLINE_LIB})

enable_testing()
add_subdirectory(tests)
if(EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
