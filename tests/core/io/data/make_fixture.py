# Writes numpy_style.npz the way numpy.savez_compressed does (zipfile, deflate,
# force_zip64 local headers), without needing numpy. Pinned test data for
# tests/core/io/test_npz.cpp; rerun to regenerate.
import struct, zipfile

def npy(descr, shape, fortran, payload):
    shape_s = "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"
    h = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, "True" if fortran else "False", shape_s)
    pad = 64 - (10 + len(h) + 1) % 64
    h = h + " " * (pad % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(h)) + h.encode() + payload

arrays = {
    # (2,3) float64 in Fortran order: C-order values 0,1,2 / 10,11,12
    "f64_fortran": npy("<f8", (2, 3), True, struct.pack("<6d", 0, 10, 1, 11, 2, 12)),
    "i32": npy("<i4", (4,), False, struct.pack("<4i", -1, 0, 7, 2147483647)),
    "u32_big": npy(">u4", (2, 2), False, struct.pack(">4I", 1, 2, 3, 4294967295)),
    "scalar": npy("<i8", (), False, struct.pack("<q", 42)),
}
with zipfile.ZipFile("numpy_style.npz", "w", compression=zipfile.ZIP_DEFLATED) as z:
    for k, v in arrays.items():
        with z.open(k + ".npy", "w", force_zip64=True) as f:
            f.write(v)
