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

foreach(name IN ITEMS test_jkr test_muller test_scenario test_surface test_contact test_cli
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
