cmake_minimum_required(VERSION 3.25)
project(mft VERSION 0.1.0 LANGUAGES C
        DESCRIPTION "Adhesive contact of a sphere on a rough viscoelastic substrate (FT/MFT model)")

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# RelWithDebInfo at -O3 like Release (CMake's default is -O2): a 10^6-cap cycle ran 7 % faster
# (docs/performance.md), with the same results to the bit (no reassociation without
# -ffast-math). Only CMake's own default is replaced: flags a user set are kept.
if(CMAKE_C_FLAGS_RELWITHDEBINFO STREQUAL "-O2 -g -DNDEBUG")
  set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG" CACHE STRING
      "Flags used by the C compiler during RELWITHDEBINFO builds." FORCE)
endif()

option(MFT_WERROR "Treat warnings as errors" OFF)
option(MFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MFT_BUILD_TESTS "Build the test suite" ON)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(UDUNITS REQUIRED IMPORTED_TARGET udunits)
find_package(OpenMP COMPONENTS C)
# MPI (docs/cluster.md): only the mft command uses it (app/mpi_run.c); the library stays
# MPI-free. On by default when an MPI C library is found (Debian: openmpi-bin libopenmpi-dev).
find_package(MPI COMPONENTS C)
find_package(Threads)
option(MFT_WITH_MPI "mpirun -n N mft run: the cycles shared over MPI ranks" ${MPI_C_FOUND})
if(MFT_WITH_MPI AND NOT (MPI_C_FOUND AND Threads_FOUND))
  message(FATAL_ERROR "MFT_WITH_MPI=ON, but no MPI C library (or no threads) was found "
          "(Debian: apt-get install openmpi-bin libopenmpi-dev)")
endif()

set(MFT_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wstrict-prototypes
    -Wmissing-prototypes -Wpedantic -Wformat=2 -Wundef)
if(CMAKE_C_COMPILER_ID MATCHES "Clang")
  # an `omp simd` loop clang cannot vectorise (under -fsanitize=undefined) is a warning, not a
  # defect: the loop is correct either way
  list(APPEND MFT_WARNINGS -Wno-pass-failed)
endif()
if(MFT_WERROR)
  list(APPEND MFT_WARNINGS -Werror)
endif()
if(MFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

set(MFT_SOURCES
  src/status.c src/memory.c src/material.c src/jkr.c src/muller.c src/scenario.c
  src/surface.c src/path_table.c src/contact.c src/output.c src/run.c src/plot.c src/paper.c src/fit.c)

# One object library, two archives: static and shared from the same compiled code.
add_library(mft_objects OBJECT ${MFT_SOURCES})
set_target_properties(mft_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(mft_objects PRIVATE ${MFT_WARNINGS})
target_compile_definitions(mft_objects PRIVATE MFT_VERSION_STRING="${PROJECT_VERSION}"
                           _POSIX_C_SOURCE=200809L)
target_include_directories(mft_objects PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(mft_objects PUBLIC PkgConfig::GSL PkgConfig::INIH PkgConfig::CJSON
                      PkgConfig::UDUNITS m)
if(OpenMP_C_FOUND)
  target_link_libraries(mft_objects PUBLIC OpenMP::OpenMP_C)
endif()

add_library(mft_static STATIC $<TARGET_OBJECTS:mft_objects>)
add_library(mft_shared SHARED $<TARGET_OBJECTS:mft_objects>)
foreach(t mft_static mft_shared)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME mft)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(${t} PUBLIC PkgConfig::GSL PkgConfig::INIH PkgConfig::CJSON
                        PkgConfig::UDUNITS m)
  if(OpenMP_C_FOUND)
    target_link_libraries(${t} PUBLIC OpenMP::OpenMP_C)
  endif()
endforeach()
set_target_properties(mft_shared PROPERTIES VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR})

add_executable(mft_cli app/main.c app/options.c app/gnuplot.c app/cmd_run.c app/cmd_surface.c
  app/cmd_plot.c app/cmd_paper.c app/cmd_fit.c)
set_target_properties(mft_cli PROPERTIES OUTPUT_NAME mft)
target_compile_options(mft_cli PRIVATE ${MFT_WARNINGS})
target_compile_definitions(mft_cli PRIVATE _POSIX_C_SOURCE=200809L
                           MFT_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/mft")
target_link_libraries(mft_cli PRIVATE mft_static)
if(MFT_WITH_MPI)
  target_sources(mft_cli PRIVATE app/mpi_run.c)
  # MPI::MPI_C's include folders are imported, hence SYSTEM: its headers do not meet -Werror
  target_link_libraries(mft_cli PRIVATE MPI::MPI_C Threads::Threads)
  target_compile_definitions(mft_cli PRIVATE MFT_WITH_MPI=1)
else()
  target_compile_definitions(mft_cli PRIVATE MFT_WITH_MPI=0)
endif()

install(TARGETS mft_static mft_shared mft_cli
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/mft DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY examples DESTINATION ${CMAKE_INSTALL_DATADIR}/mft)
# the .pc file locates the prefix from its own place, so `cmake --install --prefix` works too
file(RELATIVE_PATH MFT_PC_TO_PREFIX "${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig"
     "${CMAKE_INSTALL_PREFIX}")
configure_file(mft.pc.in ${PROJECT_BINARY_DIR}/mft.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/mft.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# bench/: measurements, not built by default (docs/performance.md)
add_executable(bench_path_merge EXCLUDE_FROM_ALL bench/path_merge.c)
target_compile_options(bench_path_merge PRIVATE ${MFT_WARNINGS})
target_link_libraries(bench_path_merge PRIVATE mft_static)
add_executable(bench_phases EXCLUDE_FROM_ALL bench/phases.c)
target_compile_options(bench_phases PRIVATE ${MFT_WARNINGS})
target_link_libraries(bench_phases PRIVATE mft_static)
add_executable(bench_dense_output EXCLUDE_FROM_ALL bench/dense_output.c)
target_compile_options(bench_dense_output PRIVATE ${MFT_WARNINGS})
target_link_libraries(bench_dense_output PRIVATE mft_static)
add_executable(bench_pull_off_scan EXCLUDE_FROM_ALL bench/pull_off_scan.c)
target_compile_options(bench_pull_off_scan PRIVATE ${MFT_WARNINGS})
target_link_libraries(bench_pull_off_scan PRIVATE mft_static)

if(MFT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
