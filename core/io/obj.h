// Triangle meshes (torch-free) and their OBJ text: "v x y z" and "f a b c" lines (1-based,
// negative = relative; polygons are fanned). Arrays are flat: vertices V*3 float (metres),
// faces F*3 int32 (0-based).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

struct TriMesh {
  std::vector<float> vertices;  // V*3
  std::vector<int32_t> faces;   // F*3
  int num_vertices() const { return static_cast<int>(vertices.size() / 3); }
  int num_faces() const { return static_cast<int>(faces.size() / 3); }
};

// mesh_from_obj / read_obj throw pd::Error naming `where` (the path) and the line on malformed input.
std::string mesh_to_obj(const TriMesh& mesh, const std::string& comment = {});
TriMesh mesh_from_obj(const std::string& text, const std::string& where);
TriMesh read_obj(const std::string& path);
void write_obj(const std::string& path, const TriMesh& mesh, const std::string& comment = {});  // atomic

}  // namespace pd
