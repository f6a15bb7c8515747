# Writes the seed corpora of the fuzzers whose formats are simple to write by hand (npy, npz,
# OpenPose JSON, PNG images and masks, PLY, OBJ, pc2/pc16, the shipped configs), one folder per target under OUT_DIR;
# fuzz_make_seeds (make_seeds.cpp) writes the others with the project's writers. Nothing written
# here is committed. Usage: python3 make_seeds.py SOURCE_DIR OUT_DIR
import json, os, struct, sys, zipfile, io, zlib

src, out = sys.argv[1], sys.argv[2]
SEP = b"\n--pd-fuzz-file--\n"  # pd_fuzz::kSeparator

def seed(target, name, data):
    os.makedirs(os.path.join(out, target), exist_ok=True)
    with open(os.path.join(out, target, name), "wb") as f:
        f.write(data)

# The .npy arrays of the pinned numpy-style archive (tests/core/io/data/make_fixture.py: Fortran
# order, big-endian, a scalar), and a float32 one made from its int32 array (same item size).
with zipfile.ZipFile(os.path.join(src, "tests/core/io/data/numpy_style.npz")) as z:
    arrays = {n[:-4]: z.read(n) for n in z.namelist()}
arrays["f32"] = arrays["i32"].replace(b"'<i4'", b"'<f4'")
for k, v in arrays.items():
    seed("npy", k + ".npy", v)
for method, name in ((zipfile.ZIP_STORED, "stored.npz"), (zipfile.ZIP_DEFLATED, "deflated.npz")):
    b = io.BytesIO()
    with zipfile.ZipFile(b, "w", compression=method) as z:
        for k, v in arrays.items():
            z.writestr(k + ".npy", v)
    seed("npz", name, b.getvalue())
with open(os.path.join(src, "tests/core/io/data/numpy_style.npz"), "rb") as f:
    seed("npz", "numpy_style.npz", f.read())

with open(os.path.join(src, "assets/samples/sample_keypoints.json"), "rb") as f:
    sample_kp = f.read()
seed("openpose", "sample.json", sample_kp)
doc = json.loads(sample_kp)
person = doc["people"][0]
coco = dict(person, pose_keypoints_2d=person["pose_keypoints_2d"][:54])
seed("openpose", "coco18.json", json.dumps({"version": 1.3, "people": [coco]}).encode())
seed("openpose", "two_people.json", json.dumps({"version": 1.3, "people": [person, person]}).encode())
seed("openpose", "nobody.json", b'{"version":1.3,"people":[]}')
seed("openpose", "folder_of_two.json", sample_kp + SEP + json.dumps({"people": [coco]}).encode())

def ply(points, ascii_=False, rgb=None):
    h = "ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" % (
        "ascii" if ascii_ else "binary_little_endian", len(points))
    if rgb:
        h += "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    h += "end_header\n"
    body = b""
    for i, p in enumerate(points):
        if ascii_:
            body += (" ".join(str(x) for x in p) + "\n").encode()
        else:
            body += struct.pack("<3f", *p) + (bytes(rgb[i]) if rgb else b"")
    return h.encode() + body
pts = [(0, 0, 0), (1, 2, 3), (-1, 0.5, 2)]
seed("ply", "binary.ply", ply(pts))
seed("ply", "rgb.ply", ply(pts, rgb=[(255, 0, 0), (0, 255, 0), (0, 0, 255)]))
seed("ply", "ascii.ply", ply(pts, ascii_=True))

seed("obj", "quad.obj", b"# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
seed("obj", "polygon.obj", b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 -2 -3\n")

def pc2(points, frames, half):
    b = b"POINTCACHE2\x00" + struct.pack("<iiffi", 1, points, 0.0, 1.0, frames)
    vals = [0.1 * i for i in range(points * frames * 3)]
    b += struct.pack("<%de" % len(vals) if half else "<%df" % len(vals), *vals)
    return b
seed("point_cache", "cache.pc2", b"\x00" + pc2(3, 2, False))
seed("point_cache", "cache.pc16", b"\x01" + pc2(3, 2, True))

configs = [(0, "fit_body.json"), (1, "fit_outfit.json"), (2, "drape_fast.json"), (2, "drape_paper.json"),
           (3, "drape_fast.json"), (4, "renderer_fast.json"), (4, "renderer_paper.json"),
           (5, "capture_appearance.json"), (6, "garments.json")]
for sel, name in configs:
    with open(os.path.join(src, "assets/configs", name), "rb") as f:
        seed("config", "%d_%s" % (sel, name), bytes([sel]) + f.read())

def png(w, h, colour_type, bit_depth, pixel):
    """A PNG of w x h; pixel(x, y) -> bytes of one pixel (colour type 0 grey, 2 RGB, 4 grey+alpha, 6 RGBA)."""
    raw = b"".join(b"\x00" + b"".join(pixel(x, y) for x in range(w)) for y in range(h))
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xffffffff)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bit_depth, colour_type, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
# fuzz_image's first byte: bit 0 JPEG name, bit 1 keep channels, bits 2-3 mask format, bit 4 allow empty.
cloth = lambda x, y: 4 <= x < 12 and 3 <= y < 13
seed("image", "rgb.png", b"\x00" + png(12, 16, 2, 8, lambda x, y: bytes([x * 20, y * 15, 128])))
seed("image", "grey_mask.png", b"\x04" + png(16, 16, 0, 8, lambda x, y: bytes([255 if cloth(x, y) else 0])))
seed("image", "grey16_mask.png", b"\x04" + png(16, 16, 0, 16, lambda x, y: struct.pack(">H", 1 if cloth(x, y) else 0)))
seed("image", "labels.png", b"\x08" + png(16, 16, 0, 8, lambda x, y: bytes([(x + y) % 20])))
seed("image", "grey_alpha.png", b"\x02" + png(16, 16, 4, 8, lambda x, y: bytes([200, 255 if cloth(x, y) else 0])))
seed("image", "rgba_paper.png", b"\x0e" + png(16, 16, 6, 8, lambda x, y: bytes([0, 0, 0, 255 if cloth(x, y) else 0])))
seed("image", "rgba_opaque.png", b"\x02" + png(16, 16, 6, 8, lambda x, y: bytes([255 if cloth(x, y) else 0] * 3 + [255])))
