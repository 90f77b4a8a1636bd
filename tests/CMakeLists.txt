pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

# The independent reference integration of Muller's ODE (GSL rk8pd, arc-length form), written
# apart from src/muller.c so that the library is checked against a second implementation.
add_library(mft_oracle STATIC oracle.c)
target_compile_options(mft_oracle PRIVATE ${MFT_WARNINGS})
target_link_libraries(mft_oracle PUBLIC PkgConfig::GSL m)

# Helpers shared by the test programs (tests/support.h).
add_library(mft_test_support STATIC support.c)
target_compile_options(mft_test_support PRIVATE ${MFT_WARNINGS})
target_compile_definitions(mft_test_support PRIVATE _POSIX_C_SOURCE=200809L
  MFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MFT_CLI="$<TARGET_FILE:mft_cli>")
target_link_libraries(mft_test_support PUBLIC PkgConfig::CMOCKA m)

# One ctest per module: tests/test_<module>.c.
function(mft_add_test name)
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE ${MFT_WARNINGS})
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L
    MFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MFT_CLI="$<TARGET_FILE:mft_cli>")
  target_link_libraries(${name} PRIVATE mft_static mft_oracle mft_test_support PkgConfig::CMOCKA)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endfunction()

# test_contact runs the parts of a split cycle as threads (an in-process stand-in for MPI)
find_package(Threads REQUIRED)

foreach(name IN ITEMS test_output test_memory test_jkr test_muller test_path_table test_scenario test_surface test_contact test_run test_cli
                     test_bad_input test_extremes test_fit test_fit_cli)
  mft_add_test(${name})
endforeach()
target_link_libraries(test_contact PRIVATE Threads::Threads)

# The install tree and its pkg-config file, used the way a downstream project would.
add_test(NAME install_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh
         ${PROJECT_BINARY_DIR})
if(MFT_SANITIZE)
  set_tests_properties(install_check PROPERTIES ENVIRONMENT "CFLAGS=-fsanitize=address,undefined")
endif()

# mft run interrupted and resumed (shell: background runs, signals, inodes).
add_test(NAME run_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_resume.sh
         $<TARGET_FILE:mft_cli> ${PROJECT_SOURCE_DIR})
# mpirun -n 2 and -n 3 against the serial run, a killed rank, SIGTERM, a failing unit.
# OpenMPI does not free everything at exit (its own, known): LeakSanitizer would fail every
# run, so leak detection is off for this test alone under MFT_SANITIZE (the serial paths are
# leak-checked by the other tests and valgrind.sh); the other ASan and UBSan checks stay on.
if(MFT_WITH_MPI)
  add_test(NAME mpi_run COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_run.sh
           $<TARGET_FILE:mft_cli> ${PROJECT_SOURCE_DIR})
  if(MFT_SANITIZE)
    set_tests_properties(mpi_run PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
  # the two share the machine's two cores with the other tests; mpi_run's timings need them
  set_tests_properties(mpi_run PROPERTIES RUN_SERIAL TRUE)
endif()
