# The windsph C side: builds the library by calling cargo and imports it;
# the FDM demo, the C and C++ tests of the C ABI (every one built with
# -Wall -Wextra -Werror -pedantic), and the install rules (library, header,
# pkg-config file, CMake package config).
cmake_minimum_required(VERSION 3.16)
project(windsph_c C CXX)

set(WINDSPH_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
# The version is Cargo.toml's.
file(STRINGS ${WINDSPH_ROOT}/Cargo.toml _version_line REGEX "^version = \"[0-9.]+\"" LIMIT_COUNT 1)
string(REGEX REPLACE "^version = \"([0-9.]+)\"" "\\1" WINDSPH_VERSION "${_version_line}")
string(REGEX MATCH "^[0-9]+" WINDSPH_VERSION_MAJOR "${WINDSPH_VERSION}")
find_program(CARGO cargo)
if(NOT CARGO)
  message(FATAL_ERROR "cargo is needed to build libwindsph")
endif()
set(WINDSPH_LIB ${WINDSPH_ROOT}/target/release/libwindsph.so)
# The library's SONAME is libwindsph.so.0: the link name the loader looks for.
# The library is the output of cargo, rebuilt when a Rust source changes.
file(GLOB_RECURSE WINDSPH_SOURCES CONFIGURE_DEPENDS ${WINDSPH_ROOT}/src/*.rs)
add_custom_command(
  OUTPUT ${WINDSPH_LIB}
  COMMAND ${CARGO} build --release --lib
  COMMAND ${CMAKE_COMMAND} -E create_symlink libwindsph.so ${WINDSPH_LIB}.0
  WORKING_DIRECTORY ${WINDSPH_ROOT}
  DEPENDS ${WINDSPH_SOURCES} ${WINDSPH_ROOT}/Cargo.toml ${WINDSPH_ROOT}/build.rs
  BYPRODUCTS ${WINDSPH_LIB}.0
  COMMENT "cargo build --release --lib")
add_custom_target(windsph_cargo ALL DEPENDS ${WINDSPH_LIB})
add_library(windsph SHARED IMPORTED)
set_target_properties(windsph PROPERTIES
  IMPORTED_LOCATION ${WINDSPH_LIB}
  IMPORTED_SONAME libwindsph.so.0
  INTERFACE_INCLUDE_DIRECTORIES ${WINDSPH_ROOT}/include)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 11)
set(STRICT -Wall -Wextra -Werror -pedantic)
set(BUNDLED_DEM WINDSPH_DEFAULT_DEM="${WINDSPH_ROOT}/data/jacksboro_fault_dem.asc")
set(SANITIZE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)

enable_testing()

# A C test of the ABI, built strict and under ASan+UBSan; extra arguments
# are more libraries to link.
function(windsph_sanitized_test name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${STRICT} ${SANITIZE})
  target_link_options(${name} PRIVATE ${SANITIZE})
  target_link_libraries(${name} PRIVATE windsph ${ARGN})
  add_dependencies(${name} windsph_cargo)
endfunction()

windsph_sanitized_test(api_test api_test.c)
target_compile_definitions(api_test PRIVATE ${BUNDLED_DEM})
add_test(NAME api_test_asan_ubsan COMMAND api_test)

windsph_sanitized_test(determinism_test determinism_test.c m)
add_test(NAME determinism_c_api COMMAND determinism_test)

windsph_sanitized_test(fuzz_test fuzz_test.c m)
add_test(NAME fuzz_asan_ubsan COMMAND fuzz_test)

find_package(Threads REQUIRED)
windsph_sanitized_test(threads_test threads_test.c m Threads::Threads)
add_test(NAME threads_asan_ubsan COMMAND threads_test)

# ThreadSanitizer, where the compiler has it: it instruments the C side
# (tsan.supp says why the library's own accesses are left out).
include(CheckCSourceRuns)
set(CMAKE_REQUIRED_FLAGS -fsanitize=thread)
set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=thread)
check_c_source_runs("int main(void) { return 0; }" HAVE_TSAN)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(HAVE_TSAN)
  add_executable(threads_test_tsan threads_test.c)
  target_compile_options(threads_test_tsan PRIVATE ${STRICT} -fsanitize=thread)
  target_link_options(threads_test_tsan PRIVATE -fsanitize=thread)
  target_link_libraries(threads_test_tsan PRIVATE windsph m Threads::Threads)
  add_dependencies(threads_test_tsan windsph_cargo)
  add_test(NAME threads_tsan COMMAND threads_test_tsan)
  set_tests_properties(threads_tsan PROPERTIES ENVIRONMENT
    "TSAN_OPTIONS=halt_on_error=1 suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
else()
  add_test(NAME threads_tsan COMMAND ${CMAKE_COMMAND} -E echo "ThreadSanitizer not available: skipped")
endif()

add_executable(cpp_test cpp_test.cpp)
target_compile_options(cpp_test PRIVATE ${STRICT})
target_link_libraries(cpp_test PRIVATE windsph)
add_dependencies(cpp_test windsph_cargo)
add_test(NAME cpp_header COMMAND cpp_test)

find_program(VALGRIND valgrind)
add_executable(api_test_plain api_test.c)
target_compile_options(api_test_plain PRIVATE ${STRICT})
target_compile_definitions(api_test_plain PRIVATE ${BUNDLED_DEM})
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

# The FDM demo: a glider soaring Pine Mountain on the bundled DEM.
add_executable(fdm_demo fdm_demo.c)
target_compile_options(fdm_demo PRIVATE ${STRICT})
target_compile_definitions(fdm_demo PRIVATE ${BUNDLED_DEM})
target_link_libraries(fdm_demo PRIVATE windsph m)
add_dependencies(fdm_demo windsph_cargo)
# With 12 m/s from 315° (across the ridge) the glider soars on ridge lift;
# in still air it sinks.
add_test(NAME fdm_ridge_lift_climbs
         COMMAND fdm_demo --wind 12 --from 315 --seconds 120 --expect climb)
set_tests_properties(fdm_ridge_lift_climbs PROPERTIES
  PASS_REGULAR_EXPRESSION "PASS: mean climb rate positive" TIMEOUT 1200)
add_test(NAME fdm_no_wind_sinks
         COMMAND fdm_demo --wind 0 --seconds 120 --expect sink)
set_tests_properties(fdm_no_wind_sinks PROPERTIES
  PASS_REGULAR_EXPRESSION "PASS: mean climb rate negative" TIMEOUT 1200)
# The demo under valgrind memcheck: one second of spin-up and one of flight
# (about a minute under valgrind).
if(VALGRIND)
  add_test(NAME fdm_demo_valgrind COMMAND ${VALGRIND} --error-exitcode=3 --leak-check=full
           --errors-for-leak-kinds=definite $<TARGET_FILE:fdm_demo>
           --wind 12 --from 315 --seconds 1 --spinup 1 --quiet)
  set_tests_properties(fdm_demo_valgrind PROPERTIES TIMEOUT 1200)
else()
  add_test(NAME fdm_demo_valgrind COMMAND ${CMAKE_COMMAND} -E echo "valgrind not found: skipped")
endif()

# Install: lib/libwindsph.so.<major> (+ the libwindsph.so link), the header,
# lib/pkgconfig/windsph.pc and lib/cmake/windsph/ for find_package(windsph).
include(CMakePackageConfigHelpers)
configure_file(cmake/windsph.pc.in ${CMAKE_CURRENT_BINARY_DIR}/windsph.pc @ONLY)
configure_file(cmake/windsph-config.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/windsph-config.cmake @ONLY)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/windsph-config-version.cmake
  VERSION ${WINDSPH_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${WINDSPH_LIB} DESTINATION lib RENAME libwindsph.so.${WINDSPH_VERSION_MAJOR}
        PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
install(CODE "execute_process(COMMAND \${CMAKE_COMMAND} -E create_symlink libwindsph.so.${WINDSPH_VERSION_MAJOR}
  \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/libwindsph.so)")
install(FILES ${WINDSPH_ROOT}/include/windsph.h DESTINATION include)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/windsph.pc DESTINATION lib/pkgconfig)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/windsph-config.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/windsph-config-version.cmake
        DESTINATION lib/cmake/windsph)
add_test(NAME install_pkgconfig_find_package
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_COMMAND} ${CMAKE_C_COMPILER}
                 ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
