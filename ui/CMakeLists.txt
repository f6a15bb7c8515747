# ui/: Dear ImGui panels, viewport interaction, application state.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
file(GLOB PD_UI_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pd_ui STATIC ${PD_UI_SRC})
target_include_directories(pd_ui PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(pd_ui PUBLIC pd_render PkgConfig::IMGUI)
target_compile_options(pd_ui PRIVATE -Wall -Wextra -Wno-unused-parameter)
