# libFuzzer targets, one per parser family (fuzz_<name>.cpp), built with POINTDRAPE_FUZZ (clang;
# every library of the tree is compiled with -fsanitize=fuzzer-no-link,address,undefined, and
# these link libFuzzer's main with -fsanitize=fuzzer). fuzz_make_seeds writes their seed corpora;
# run_fuzzers.sh runs them for a set time. Each target also has a short ctest run (label fuzz).
if(NOT PD_HAVE_IMAGE)
  message(FATAL_ERROR "POINTDRAPE_FUZZ needs OpenCV (the image, session and capture loaders)")
endif()
# Each target links the lowest stage that has its loader (so the first build here can start
# fuzzing the I/O loaders before the later stages are compiled).
set(PD_FUZZ_LIBS_npy pd_io)
set(PD_FUZZ_LIBS_openpose pd_io)
set(PD_FUZZ_LIBS_ply pd_io)
set(PD_FUZZ_LIBS_obj pd_io)
set(PD_FUZZ_LIBS_image pd_image)
set(PD_FUZZ_LIBS_npz pd_body)
set(PD_FUZZ_LIBS_point_cache pd_garment)
set(PD_FUZZ_LIBS_cloth3d_info pd_garment)
set(PD_FUZZ_LIBS_model pd_drape)
set(PD_FUZZ_LIBS_session pd_fit)
set(PD_FUZZ_LIBS_config pd_appearance)
set(PD_FUZZ_LIBS_appearance pd_appearance)
set(PD_FUZZ_LIBS_capture pd_appearance)
file(GLOB PD_FUZZ_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(PD_FUZZ_TARGETS "")
foreach(src ${PD_FUZZ_SRC})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" short ${name})
  if(NOT PD_FUZZ_LIBS_${short})
    message(FATAL_ERROR "tests/fuzz: name the libraries of ${name} (PD_FUZZ_LIBS_${short})")
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${PD_FUZZ_LIBS_${short}})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  pd_use_torch_pch(${name})
  list(APPEND PD_FUZZ_TARGETS ${name})
endforeach()

add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE pd_appearance)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(fuzz_make_seeds PRIVATE PD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
pd_use_torch_pch(fuzz_make_seeds)

# Short runs in the test suite: the seeds once (a fixture), then each target for
# POINTDRAPE_FUZZ_TEST_SECONDS with its own scratch corpus.
set(POINTDRAPE_FUZZ_TEST_SECONDS 20 CACHE STRING "Seconds of each fuzz target's ctest run")
add_test(NAME fuzz_seeds
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzers.sh --build ${CMAKE_BINARY_DIR} --seeds-only)
set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP pd_fuzz_seeds LABELS fuzz TIMEOUT 300)
foreach(name ${PD_FUZZ_TARGETS})
  string(REGEX REPLACE "^fuzz_" "" short ${name})
  add_test(NAME ${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzers.sh --build ${CMAKE_BINARY_DIR} --scratch
                   ${short} ${POINTDRAPE_FUZZ_TEST_SECONDS})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED pd_fuzz_seeds LABELS fuzz TIMEOUT 300)
endforeach()
