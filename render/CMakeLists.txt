# render/: OpenGL 3.3 core renderer. GLFW window or EGL surfaceless; no ImGui.
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glm REQUIRED)
find_package(PkgConfig REQUIRED)
if(NOT PD_HAVE_IMAGE)
  message(FATAL_ERROR "render/ needs OpenCV (PNG and image I/O through core/io, library pd_image)")
endif()

# The GLSL sources in assets/shaders/ are embedded into the library at configure
# time (render/embedded_shaders.h), so the binary never depends on finding them.
file(GLOB PD_SHADER_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/assets/shaders/*.vert
     ${CMAKE_SOURCE_DIR}/assets/shaders/*.frag)
list(SORT PD_SHADER_FILES)
set(PD_SHADER_ENTRIES "")
foreach(f ${PD_SHADER_FILES})
  get_filename_component(_name ${f} NAME)
  file(READ ${f} _text)
  string(APPEND PD_SHADER_ENTRIES "    {\"${_name}\", R\"pdglsl(${_text})pdglsl\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/embedded_shaders.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp @ONLY)

file(GLOB PD_RENDER_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pd_render STATIC ${PD_RENDER_SRC} ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
target_include_directories(pd_render PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(pd_render PUBLIC pd_core glfw OpenGL::OpenGL OpenGL::EGL glm::glm pd_image)
target_compile_definitions(pd_render PUBLIC GL_GLEXT_PROTOTYPES=1 GLM_FORCE_RADIANS=1 GLFW_INCLUDE_NONE=1)
target_compile_options(pd_render PRIVATE -Wall -Wextra -Wno-unused-parameter)
