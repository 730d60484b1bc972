# C and C++ tests of the windsph C ABI. Builds the library by calling cargo,
# imports it, and builds every test with -Wall -Wextra -Werror -pedantic.
cmake_minimum_required(VERSION 3.16)
project(windsph_c C CXX)

set(WINDSPH_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
find_program(CARGO cargo)
if(NOT CARGO)
  message(FATAL_ERROR "cargo is needed to build libwindsph")
endif()
set(WINDSPH_LIB ${WINDSPH_ROOT}/target/release/libwindsph.so)
# The library's SONAME is libwindsph.so.0: the link name the loader looks for.
add_custom_target(windsph_cargo ALL
  COMMAND ${CARGO} build --release --lib
  COMMAND ${CMAKE_COMMAND} -E create_symlink libwindsph.so ${WINDSPH_LIB}.0
  WORKING_DIRECTORY ${WINDSPH_ROOT}
  BYPRODUCTS ${WINDSPH_LIB} ${WINDSPH_LIB}.0
  COMMENT "cargo build --release --lib")
add_library(windsph SHARED IMPORTED)
set_target_properties(windsph PROPERTIES
  IMPORTED_LOCATION ${WINDSPH_LIB}
  IMPORTED_SONAME libwindsph.so.0
  INTERFACE_INCLUDE_DIRECTORIES ${WINDSPH_ROOT}/include)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 11)
set(STRICT -Wall -Wextra -Werror -pedantic)
set(SANITIZE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)

enable_testing()

add_executable(api_test api_test.c)
target_compile_options(api_test PRIVATE ${STRICT} ${SANITIZE})
target_link_options(api_test PRIVATE ${SANITIZE})
target_link_libraries(api_test PRIVATE windsph)
add_dependencies(api_test windsph_cargo)
add_test(NAME api_test_asan_ubsan COMMAND api_test)

add_executable(cpp_test cpp_test.cpp)
target_compile_options(cpp_test PRIVATE ${STRICT})
target_link_libraries(cpp_test PRIVATE windsph)
add_dependencies(cpp_test windsph_cargo)
add_test(NAME cpp_header COMMAND cpp_test)

find_program(VALGRIND valgrind)
add_executable(api_test_plain api_test.c)
target_compile_options(api_test_plain PRIVATE ${STRICT})
target_link_libraries(api_test_plain PRIVATE windsph)
add_dependencies(api_test_plain windsph_cargo)
if(VALGRIND)
  add_test(NAME api_test_valgrind COMMAND ${VALGRIND} --error-exitcode=3 --leak-check=full
           --errors-for-leak-kinds=definite $<TARGET_FILE:api_test_plain>)
else()
  add_test(NAME api_test_valgrind COMMAND ${CMAKE_COMMAND} -E echo "valgrind not found: skipped")
endif()

add_test(NAME exports_and_soname
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_library.sh ${WINDSPH_LIB})
