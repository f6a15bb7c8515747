// OBJ triangle meshes.
#include <gtest/gtest.h>

#include "core/io/obj.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"

using namespace pd;

TEST(Obj, RoundTripFansPolygonsAndNamesTheBadLine) {
  const TempDir tmp("pd_obj");
  TriMesh quad;
  quad.vertices = {0, 0, 0, 1, 0, 0, 1, 1, 0.5f, 0, 1, 0};
  quad.faces = {0, 1, 2, 0, 2, 3};
  const std::string path = (tmp.dir / "quad.obj").string();
  write_obj(path, quad, "a quad");
  const TriMesh back = read_obj(path);
  EXPECT_EQ(back.vertices, quad.vertices);
  EXPECT_EQ(back.faces, quad.faces);
  // A polygon (with texture/normal indices and a relative index) is fanned into triangles.
  const TriMesh fan = mesh_from_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1 2/2 3/3 -1\n", "fan");
  EXPECT_EQ(fan.faces, (std::vector<int32_t>{0, 1, 2, 0, 2, 3}));
  try {
    mesh_from_obj("v 0 0 0\nv 1 0 0\nf 1 2 7\n", "bad.obj");
    FAIL() << "an out-of-range face index was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.obj:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(mesh_from_obj("# nothing\n", "empty.obj"), Error);
}
