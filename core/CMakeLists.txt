# core/: the library. No GL, GLFW or ImGui here. One static library per stage,
# so a stage builds (and its tests run) without the stages after it.

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio)

# pd_stage(name dir deps...): a torch library from core/<dir>/*.cpp, or an
# INTERFACE library while the folder has no sources yet.
function(pd_stage name dir)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  list(FILTER _src EXCLUDE REGEX "/(image_[^/]*|session_io)\\.cpp$")
  if(_src)
    pd_torch_library(${name} ${_src})
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARGN} ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
  endif()
endfunction()

# util: plain C++ (logging, jobs, progress, paths, atomic files) - no torch.
file(GLOB PD_UTIL_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/util/*.cpp)
add_library(pd_util STATIC ${PD_UTIL_SRC})
target_include_directories(pd_util PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(pd_util PUBLIC Threads::Threads nlohmann_json::nlohmann_json)
target_compile_options(pd_util PRIVATE -Wall -Wextra)
target_compile_definitions(pd_util PRIVATE
  POINTDRAPE_SOURCE_ASSETS="${POINTDRAPE_SOURCE_ASSETS}"
  POINTDRAPE_INSTALL_ASSETS="${POINTDRAPE_INSTALL_ASSETS}"
  POINTDRAPE_VERSION="${PROJECT_VERSION}")

# geom: plain C++ (the pinhole camera, axis-angle rotations, the CPU rasteriser, the point index
# and a cloud's local planes) - no torch.
file(GLOB PD_GEOM_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/geom/*.cpp)
add_library(pd_geom STATIC ${PD_GEOM_SRC})
target_include_directories(pd_geom PUBLIC ${CMAKE_SOURCE_DIR})
# The point index (nanoflann) and the clouds' local planes (Eigen): both header-only.
find_package(Eigen3 REQUIRED NO_MODULE)
find_path(PD_NANOFLANN_INCLUDE nanoflann.hpp REQUIRED)
target_include_directories(pd_geom PRIVATE ${PD_NANOFLANN_INCLUDE})
target_link_libraries(pd_geom PUBLIC pd_util PRIVATE Eigen3::Eigen)
target_compile_options(pd_geom PRIVATE -Wall -Wextra)

pd_stage(pd_io io pd_util pd_geom ZLIB::ZLIB)
pd_stage(pd_body body pd_io)
pd_stage(pd_garment garment pd_body)
pd_stage(pd_drape drape pd_garment)
# The draping kernels (core/drape/ops.cpp) are built for AVX2 + FMA on x86-64; every DrapeNet
# checks the CPU first (drape_ops::kernel_isa_problem: a clear error, not SIGILL).
# -DPOINTDRAPE_KERNELS_AVX2=OFF builds them for the x86-64 baseline (1.06-1.25x slower, by host).
option(POINTDRAPE_KERNELS_AVX2 "Build the draping kernels for AVX2 + FMA (x86-64)" ON)
if(TARGET pd_drape AND POINTDRAPE_KERNELS_AVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64"
   AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  get_target_property(_pd_drape_type pd_drape TYPE)
  if(NOT _pd_drape_type STREQUAL "INTERFACE_LIBRARY")
    target_compile_definitions(pd_drape PUBLIC PD_DRAPE_KERNELS_AVX2=1)
  endif()
endif()

# Image I/O (core/io/image_*.cpp) and the fit session folder (core/io/session_io.cpp, which
# writes its images) need OpenCV: not part of the training path.
file(GLOB PD_IMAGE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/image_*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/session_io.cpp)
if(OpenCV_FOUND AND PD_IMAGE_SRC)
  pd_torch_library(pd_image ${PD_IMAGE_SRC})
  target_link_libraries(pd_image PUBLIC pd_io ${OpenCV_LIBS})
  target_include_directories(pd_image PUBLIC ${OpenCV_INCLUDE_DIRS})
  set(PD_HAVE_IMAGE ON PARENT_SCOPE)
  set(PD_HAVE_IMAGE ON)
  # Garment previews write PNG through core/io (without OpenCV only PPM: a clear error for PNG).
  target_link_libraries(pd_garment PUBLIC pd_image)
  target_compile_definitions(pd_garment PRIVATE POINTDRAPE_HAVE_IMAGE=1)
  pd_stage(pd_fit fit pd_drape pd_image)
  pd_stage(pd_appearance appearance pd_fit)
else()
  add_library(pd_image INTERFACE)
  add_library(pd_fit INTERFACE)
  add_library(pd_appearance INTERFACE)
endif()

# eval: the measurements of the stages below it - eval-drape, the sampling floor and dataset
# distances, eval-geometry, the benches and the sample maker. Without OpenCV only the draping
# network's (eval_drape, dataset_distance, drape_bench) build, with the training path.
file(GLOB PD_EVAL_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/eval/*.cpp)
if(PD_HAVE_IMAGE)
  pd_torch_library(pd_eval ${PD_EVAL_SRC})
  target_link_libraries(pd_eval PUBLIC pd_drape pd_fit pd_appearance)
else()
  list(FILTER PD_EVAL_SRC INCLUDE REGEX "/(eval_drape|dataset_distance|drape_bench)\\.cpp$")
  pd_torch_library(pd_eval ${PD_EVAL_SRC})
  target_link_libraries(pd_eval PUBLIC pd_drape)
endif()

# export: a session's outfit and body out to PLY, OBJ and glTF binary (tinygltf); the outfit mesh by
# Poisson reconstruction (CGAL + Eigen, header-only) in one translation unit of its own library,
# compiled alone (the Ninja job pool; with make keep -j1): several minutes and 2-3 GB. Without
# CGAL the export builds and the mesh is a clear error.
if(PD_HAVE_IMAGE)
  find_package(TinyGLTF REQUIRED)
  find_package(Eigen3 REQUIRED NO_MODULE)
  find_package(CGAL QUIET)
  add_library(pd_export_poisson STATIC ${CMAKE_CURRENT_SOURCE_DIR}/export/poisson_cgal.cpp)
  target_include_directories(pd_export_poisson PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(pd_export_poisson PRIVATE pd_util)
  if(CGAL_FOUND)
    include(CGAL_Eigen3_support)
    target_link_libraries(pd_export_poisson PRIVATE CGAL::CGAL CGAL::Eigen3_support)
    target_compile_definitions(pd_export_poisson PRIVATE PD_EXPORT_HAVE_CGAL=1)
    set_property(GLOBAL APPEND PROPERTY JOB_POOLS pd_cgal=1)
    set_property(TARGET pd_export_poisson PROPERTY JOB_POOL_COMPILE pd_cgal)
    if(POINTDRAPE_SANITIZE)
      # CGAL's own code, inlined into this one unit, trips UBSan (a reference bound to its null
      # starting hint in Poisson_reconstruction_function.h); a runtime suppression cannot take it
      # (-fno-sanitize-recover). clang: UBSan off for the CGAL headers only, this file's own code
      # keeps every check (tests/sanitizers/ubsan_ignore_cgal.txt); other compilers have no
      # ignore-list: the null check alone is off for this unit.
      if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        set(_pd_cgal_ignore ${CMAKE_SOURCE_DIR}/tests/sanitizers/ubsan_ignore_cgal.txt)
        target_compile_options(pd_export_poisson PRIVATE "-fsanitize-ignorelist=${_pd_cgal_ignore}")
        set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/export/poisson_cgal.cpp APPEND PROPERTY OBJECT_DEPENDS
                     ${_pd_cgal_ignore})
      else()
        target_compile_options(pd_export_poisson PRIVATE -fno-sanitize=null)
      endif()
    endif()
  else()
    message(STATUS "CGAL not found: the export builds without the Poisson mesh (packaging/setup-deps.sh)")
  endif()
  file(GLOB PD_EXPORT_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/export/*.cpp)
  list(FILTER PD_EXPORT_SRC EXCLUDE REGEX "/poisson_cgal\\.cpp$")
  pd_torch_library(pd_export ${PD_EXPORT_SRC})
  target_link_libraries(pd_export PUBLIC pd_fit pd_appearance PRIVATE pd_export_poisson TinyGLTF::TinyGLTF Eigen3::Eigen)
endif()

add_library(pd_core INTERFACE)
target_link_libraries(pd_core INTERFACE pd_util pd_geom pd_io pd_body pd_garment pd_drape pd_eval)
if(PD_HAVE_IMAGE)
  target_link_libraries(pd_core INTERFACE pd_image pd_fit pd_appearance pd_export)
  target_compile_definitions(pd_core INTERFACE POINTDRAPE_HAVE_IMAGE=1)
endif()
