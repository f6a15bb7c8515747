# tests/ mirrors the source tree: tests/core/<stage>/, tests/render/, tests/ui/.
# Each folder becomes one gtest executable; every TEST is its own ctest entry.
find_package(GTest REQUIRED)
include(GoogleTest)

# pd_test_folder(dir libs...)
function(pd_test_folder dir)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT _src)
    return()
  endif()
  string(REPLACE "/" "_" _name "test_${dir}")
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE ${ARGN} ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX GTest::gtest GTest::gtest_main)
  target_include_directories(${_name} PRIVATE ${CMAKE_SOURCE_DIR})
  pd_use_torch_pch(${_name})
  target_compile_definitions(${_name} PRIVATE
    PD_TEST_BINARY="$<TARGET_FILE:pointdrape>"
    PD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${_name} pointdrape)
  if(POINTDRAPE_SANITIZE)
    # Under ASan + UBSan a test process takes seconds to start (libtorch's static initialisers
    # through the sanitizer's allocator, docs/BENCHMARKS.md): the binary's tests run in
    # POINTDRAPE_SANITIZE_SHARDS processes (gtest sharding) instead of one process per test.
    foreach(_shard RANGE 1 ${POINTDRAPE_SANITIZE_SHARDS})
      math(EXPR _index "${_shard} - 1")
      add_test(NAME ${_name}.shard${_shard} COMMAND ${_name})
      # 7200 s: test_core_eval's first shard ran past 3600 s in the whole-suite run (BENCHMARKS).
      set_tests_properties(${_name}.shard${_shard} PROPERTIES TIMEOUT 7200 ENVIRONMENT
        "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive;GTEST_TOTAL_SHARDS=${POINTDRAPE_SANITIZE_SHARDS};GTEST_SHARD_INDEX=${_index}")
    endforeach()
  else()
    # One OpenMP thread per test: ctest runs two tests at once on two cores, and two threads each
    # oversubscribe them; on a loaded host the barrier waits made one video test 2.4x slower
    # (81 s -> 194 s beside another test) and push it past the timeout.
    gtest_discover_tests(${_name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive")
  endif()
endfunction()
set(POINTDRAPE_SANITIZE_SHARDS 2 CACHE STRING "Processes per test binary in a POINTDRAPE_SANITIZE build")

pd_test_folder(core/util pd_util)
pd_test_folder(core/geom pd_geom)
pd_test_folder(core/io pd_io)
if(PD_HAVE_IMAGE)
  # The image and mask loader tests (tests/core/io/test_image_robust.cpp) need pd_image.
  target_link_libraries(test_core_io PRIVATE pd_image)
  target_compile_definitions(test_core_io PRIVATE PD_TEST_HAVE_IMAGE=1)
endif()
# libmatio, where installed, is the independent writer and reader the MAT v5 tests
# (tests/core/io/test_mat5.cpp) check core/io/mat5 against; the product does not use it.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(MATIO QUIET IMPORTED_TARGET matio)
endif()
if(MATIO_FOUND)
  target_link_libraries(test_core_io PRIVATE PkgConfig::MATIO)
  target_compile_definitions(test_core_io PRIVATE PD_TEST_HAVE_MATIO=1)
endif()
pd_test_folder(core/body pd_body)
pd_test_folder(core/garment pd_garment)
pd_test_folder(core/drape pd_drape)
pd_test_folder(core/eval pd_eval)
if(PD_HAVE_IMAGE)
  pd_test_folder(core/fit pd_fit)
  pd_test_folder(core/appearance pd_appearance)
  pd_test_folder(core/export pd_export)
  find_package(TinyGLTF REQUIRED)
  target_link_libraries(test_core_export PRIVATE TinyGLTF::TinyGLTF)
endif()
if(POINTDRAPE_GUI)
  pd_test_folder(render pd_render)
  pd_test_folder(ui pd_ui)
  # The GUI on EGL headless, in its own process: tests/ui/ uses GLX (GLFW under xvfb), and
  # GLVND may hang switching from EGL to GLX in one process.
  pd_test_folder(ui_headless pd_ui)
endif()

# The Debian package (tests/packaging/test_deb.sh): cpack, dpkg -x into a scratch root, the
# unpacked binary's body-info and a headless render. Needs dpkg-deb and dpkg-shlibdeps (dpkg-dev).
find_program(PD_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(PD_DPKG_SHLIBDEPS AND POINTDRAPE_GUI)
  add_test(NAME Packaging.DebBuildsUnpacksAndRuns
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/packaging/test_deb.sh ${CMAKE_BINARY_DIR} ${PROJECT_VERSION}
                   ${CMAKE_CPACK_COMMAND})
  set_tests_properties(Packaging.DebBuildsUnpacksAndRuns PROPERTIES TIMEOUT 300 LABELS packaging
                       ENVIRONMENT "OMP_NUM_THREADS=2")
endif()
