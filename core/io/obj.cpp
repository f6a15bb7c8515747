// OBJ triangle meshes (see obj.h).
#include "core/io/obj.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

std::string mesh_to_obj(const TriMesh& mesh, const std::string& comment) {
  std::string out;
  out.reserve(mesh.vertices.size() * 12 + mesh.faces.size() * 8 + 64);
  if (!comment.empty()) out += "# " + comment + "\n";
  char buf[96];
  for (size_t i = 0; i + 2 < mesh.vertices.size(); i += 3) {
    std::snprintf(buf, sizeof buf, "v %.6f %.6f %.6f\n", mesh.vertices[i], mesh.vertices[i + 1], mesh.vertices[i + 2]);
    out += buf;
  }
  for (size_t f = 0; f + 2 < mesh.faces.size(); f += 3) {
    std::snprintf(buf, sizeof buf, "f %d %d %d\n", mesh.faces[f] + 1, mesh.faces[f + 1] + 1, mesh.faces[f + 2] + 1);
    out += buf;
  }
  return out;
}

TriMesh mesh_from_obj(const std::string& text, const std::string& where) {
  TriMesh mesh;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<int32_t> poly;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() < 2) continue;
    if (line[0] == 'v' && line[1] == ' ') {
      float x, y, z;
      if (std::sscanf(line.c_str() + 2, "%f %f %f", &x, &y, &z) != 3 || !std::isfinite(x) || !std::isfinite(y) ||
          !std::isfinite(z))
        throw_error(where + ":" + std::to_string(line_no), "expected 'v x y z' with three finite numbers");
      mesh.vertices.insert(mesh.vertices.end(), {x, y, z});
    } else if (line[0] == 'f' && line[1] == ' ') {
      poly.clear();
      std::istringstream fs(line.substr(2));
      std::string tok;
      while (fs >> tok) {
        long idx = 0;
        try {
          idx = std::stol(tok.substr(0, tok.find('/')));
        } catch (...) {
          throw_error(where + ":" + std::to_string(line_no), "bad face index '" + tok + "'");
        }
        long nv = mesh.num_vertices();
        if (idx < 0) idx = nv + idx + 1;
        if (idx < 1 || idx > nv)
          throw_error(where + ":" + std::to_string(line_no),
                      "face index " + tok + " out of range 1.." + std::to_string(nv));
        poly.push_back(static_cast<int32_t>(idx - 1));
      }
      if (poly.size() < 3) throw_error(where + ":" + std::to_string(line_no), "face with fewer than 3 vertices");
      for (size_t k = 1; k + 1 < poly.size(); ++k) mesh.faces.insert(mesh.faces.end(), {poly[0], poly[k], poly[k + 1]});
    }
  }
  if (mesh.num_vertices() == 0) throw_error(where, "no vertices ('v' lines) found");
  return mesh;
}

TriMesh read_obj(const std::string& path) { return mesh_from_obj(read_file(path), path); }

void write_obj(const std::string& path, const TriMesh& mesh, const std::string& comment) {
  write_file_atomic(path, mesh_to_obj(mesh, comment));
}

}  // namespace pd
