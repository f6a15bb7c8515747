// libFuzzer target: OBJ meshes (core/io/obj.h mesh_from_obj); an accepted mesh's faces must
// index its vertices, and it must survive a write/parse round trip.
#include "core/io/obj.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  PD_FUZZ_TRY({
    pd::TriMesh mesh = pd::mesh_from_obj(text, "fuzz.obj");
    for (auto f : mesh.faces)
      if (f < 0 || f >= mesh.num_vertices()) __builtin_trap();
    pd::TriMesh back = pd::mesh_from_obj(pd::mesh_to_obj(mesh), "round trip");
    if (back.num_faces() != mesh.num_faces()) __builtin_trap();
  });
  return 0;
}
