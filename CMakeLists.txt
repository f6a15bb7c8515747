cmake_minimum_required(VERSION 3.18)
project(PointDrape VERSION 0.16.0 LANGUAGES CXX)

# PointDrape: point-based clothing modelling (see docs/ARCHITECTURE.md).
# POINTDRAPE_GUI=OFF builds only the libtorch training path (core/ + app),
# e.g. on a machine that has PyTorch's bundled libtorch and no GL packages.
option(POINTDRAPE_GUI "Build the OpenGL/ImGui viewport (render/, ui/)" ON)
option(POINTDRAPE_TESTS "Build the test suite" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Torch REQUIRED)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

# Sanitizer and fuzzing builds (docs/RELIABILITY.md, tests/fuzz/): set globally, before any
# target, so every library, test and the shared precompiled torch header compile with the same
# flags. Use their own build folder (e.g. build-fuzz). libtorch, OpenCV and OpenMP are not
# instrumented: run with tests/sanitizers/env.sh (ASAN_OPTIONS and suppressions).
option(POINTDRAPE_SANITIZE "Build everything with ASan + UBSan" OFF)
option(POINTDRAPE_FUZZ "Build the libFuzzer targets (tests/fuzz; needs clang; implies POINTDRAPE_SANITIZE)" OFF)
if(POINTDRAPE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "POINTDRAPE_FUZZ needs clang (libFuzzer): configure a new build folder with "
                        "-DCMAKE_CXX_COMPILER=clang++ (Debian: clang-14, libclang-rt-14-dev)")
  endif()
  set(POINTDRAPE_SANITIZE ON CACHE BOOL "Build everything with ASan + UBSan" FORCE)
  # Coverage instrumentation everywhere; the fuzz executables link libFuzzer's main (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(POINTDRAPE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Where the executable finds assets/ when run from the build tree.
set(POINTDRAPE_SOURCE_ASSETS "${CMAKE_SOURCE_DIR}/assets")
set(POINTDRAPE_INSTALL_ASSETS "${CMAKE_INSTALL_PREFIX}/share/pointdrape/assets")

# One precompiled torch header for the whole build: pd_torch_pch owns it and every
# libtorch target reuses it (pd_use_torch_pch). A copy per target was ~570 MB of disk
# and ~40 s of compile each, 15 times over. Targets reusing it must compile with the
# same code-generation flags (libtorch's and OpenMP's, which they all link); GCC
# falls back to the plain header if one does not (-Winvalid-pch says so).
add_library(pd_torch_pch OBJECT ${CMAKE_SOURCE_DIR}/core/torch_pch.cpp)
target_link_libraries(pd_torch_pch PUBLIC ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
target_precompile_headers(pd_torch_pch PRIVATE ${CMAKE_SOURCE_DIR}/core/torch_pch.h)
function(pd_use_torch_pch name)
  target_precompile_headers(${name} REUSE_FROM pd_torch_pch)
endfunction()

# pd_torch_library(name sources...): a static library that links libtorch and
# compiles with the shared precompiled torch header.
function(pd_torch_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  pd_use_torch_pch(${name})
endfunction()

add_subdirectory(core)
if(POINTDRAPE_GUI)
  add_subdirectory(render)
  add_subdirectory(ui)
endif()
add_subdirectory(app)

if(POINTDRAPE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(POINTDRAPE_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

include(GNUInstallDirs)
install(DIRECTORY assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pointdrape/assets)
install(FILES packaging/pointdrape.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications OPTIONAL)
install(FILES packaging/pointdrape.png DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/256x256/apps OPTIONAL)
install(FILES packaging/pointdrape.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/mime/packages)

# The Debian package: `cmake --build build --target package` (or `cd build && cpack -G DEB`) writes
# build/pointdrape_<version>_<arch>.deb; `sudo apt install ./pointdrape_*.deb` installs it with its
# dependencies. The version is the project's (above). Depends comes from dpkg-shlibdeps (the
# libraries the binary links: libtorch1.13, libopencv-*406, libglfw3, ...) plus libgl1, which GLFW
# opens at run time; Recommends what makes it work well: Mesa's EGL/GL drivers (headless render,
# software GL), the GUI's font, an optimised BLAS, the MIME database. The binary finds its assets
# beside itself (<prefix>/bin/../share/pointdrape/assets, core/util/files.cpp), so the package also
# runs unpacked anywhere (`dpkg -x`). tests/packaging/test_deb.sh builds and checks it.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pointdrape)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "PointDrape maintainers")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Try outfits on avatars with point-based clothing models")
set(CPACK_PACKAGE_DESCRIPTION "PointDrape fits a body and a point-cloud outfit to a photo, drapes outfits on any pose and shape with a neural draping network, and renders their appearance (Point-Based Modeling of Human Clothing, ICCV 2021). GUI and command line; CPU only.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libgl1")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS
    "libegl-mesa0, libgl1-mesa-dri, libglx-mesa0, fonts-dejavu-core, libopenblas0-openmp, shared-mime-info, desktop-file-utils")
include(CPack)
