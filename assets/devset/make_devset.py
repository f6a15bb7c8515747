#!/usr/bin/env python3
"""Builds the real-photo development set (devset.json) from local checkouts of its sources.

Fetches nothing. Give the checkouts of the repositories devset.json names (at the commits it
names); every copied file is checked against its git blob hash. Writes OUT/photo_set.json (what
`pointdrape bench photo-set --set OUT` reads) and, per photo:
  OUT/images/<name>.<ext>          the photo, unchanged
  OUT/masks/<name>_cloth.png       cloth mask from the label map (255 = a cloth_classes label)
  OUT/masks/<name>_person.png      person mask from the label map (255 = not a not_person_classes label)
  OUT/keypoints/<name>_keypoints.json   our BODY_25 keypoints (copied from keypoints/)
Photos without a label map get no masks (the bench then reports their body fit only).
Photos of a repository not given are skipped with a message.

  python3 assets/devset/make_devset.py --repo bearpaw/clothing-co-parsing=PATH \
      [--repo yfeng95/PIXIE=PATH] --out OUT

Standard library only (the label maps are MATLAB v5 .mat files: read here; PNGs written here).
"""
import argparse
import hashlib
import json
import os
import shutil
import struct
import sys
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def blob_hash(data):
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def read_checked(path, want):
    if not os.path.isfile(path):
        sys.exit(f"{path}: missing (is the checkout at the commit devset.json names?)")
    with open(path, "rb") as f:
        data = f.read()
    got = blob_hash(data)
    if got != want:
        sys.exit(f"{path}: git blob {got}, expected {want} (another version of the file?)")
    return data


# ---------------------------------------------------------------- MATLAB v5: one numeric matrix
MI_INT8, MI_UINT8, MI_INT16, MI_UINT16, MI_INT32, MI_UINT32 = 1, 2, 3, 4, 5, 6
MI_DOUBLE, MI_MATRIX, MI_COMPRESSED = 9, 14, 15
NUMERIC = {MI_INT8: "b", MI_UINT8: "B", MI_INT16: "h", MI_UINT16: "H", MI_INT32: "i", MI_UINT32: "I", MI_DOUBLE: "d"}


def elements(buf, where):
    """Yields (type, payload) of the data elements in buf (small-element format included)."""
    i = 0
    while i + 8 <= len(buf):
        t, n = struct.unpack_from("<II", buf, i)
        if t >> 16:  # small element: 2-byte size, 2-byte type, up to 4 bytes of data
            n, t = t >> 16, t & 0xFFFF
            yield t, buf[i + 4:i + 4 + n]
            i += 8
            continue
        if i + 8 + n > len(buf):
            sys.exit(f"{where}: a data element runs past the end of the file")
        yield t, buf[i + 8:i + 8 + n]
        i += 8 + n if t == MI_COMPRESSED else 8 + (n + 7) // 8 * 8


def mat_matrix(data, name, where):
    """The 2-D numeric variable `name` of a little-endian MAT v5 file: (rows, cols, values column-major)."""
    if len(data) < 128 or not data.startswith(b"MATLAB 5.0") or data[126:128] != b"IM":
        sys.exit(f"{where}: not a little-endian MATLAB 5.0 MAT-file")
    for t, payload in elements(data[128:], where):
        if t == MI_COMPRESSED:
            payload = zlib.decompress(payload)
            t, payload = next(elements(payload, where))
        if t != MI_MATRIX:
            continue
        parts = list(elements(payload, where))
        if len(parts) < 4:
            continue
        dims = struct.unpack("<%di" % (len(parts[1][1]) // 4), parts[1][1])
        var = parts[2][1].decode("latin1")
        if var != name:
            continue
        if len(dims) != 2:
            sys.exit(f"{where}: variable '{name}' has {len(dims)} dimensions, expected 2")
        vt, raw = parts[3]
        if vt not in NUMERIC:
            sys.exit(f"{where}: variable '{name}' has data type {vt}, expected a numeric type")
        count = dims[0] * dims[1]
        values = struct.unpack("<%d%s" % (count, NUMERIC[vt]), raw[:count * struct.calcsize(NUMERIC[vt])])
        return dims[0], dims[1], values
    sys.exit(f"{where}: no variable '{name}'")


def write_grey_png(path, width, height, rows):
    raw = b"".join(b"\0" + bytes(r) for r in rows)

    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(png)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repo", action="append", default=[], help="owner/name=PATH of a local checkout")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    repos = {}
    for r in a.repo:
        if "=" not in r:
            sys.exit(f"--repo {r}: expected owner/name=PATH")
        k, v = r.split("=", 1)
        repos[k] = v
    with open(os.path.join(HERE, "devset.json")) as f:
        spec = json.load(f)
    cloth = set(spec["cloth_classes"].values())
    not_person = set(spec["not_person_classes"].values())
    for sub in ("images", "masks", "keypoints"):
        os.makedirs(os.path.join(a.out, sub), exist_ok=True)
    listed = []
    for p in spec["photos"]:
        root = repos.get(p["repo"])
        if root is None:
            print(f"{p['name']}: skipped ({p['repo']} not given)")
            continue
        data = read_checked(os.path.join(root, p["path"]), p["blob"])
        image = os.path.join("images", p["name"] + os.path.splitext(p["path"])[1].lower())
        with open(os.path.join(a.out, image), "wb") as f:
            f.write(data)
        kp = os.path.join("keypoints", p["name"] + "_keypoints.json")
        shutil.copyfile(os.path.join(HERE, p["keypoints"]), os.path.join(a.out, kp))
        entry = {"name": p["name"], "image": image, "keypoints": kp, "view": p["view"], "clothing": p["clothing"]}
        if p.get("annotation"):
            where = os.path.join(root, p["annotation"])
            rows_n, cols_n, v = mat_matrix(read_checked(where, p["annotation_blob"]), "groundtruth", where)
            if [cols_n, rows_n] != p["image_size"]:
                sys.exit(f"{where}: label map {cols_n}x{rows_n}, the photo is {p['image_size'][0]}x{p['image_size'][1]}")
            labels = [[int(v[c * rows_n + r]) for c in range(cols_n)] for r in range(rows_n)]  # column-major
            for kind, keep in (("cloth", lambda x: x in cloth), ("person", lambda x: x not in not_person)):
                out = os.path.join("masks", f"{p['name']}_{kind}.png")
                write_grey_png(os.path.join(a.out, out), cols_n, rows_n, [[255 if keep(x) else 0 for x in r] for r in labels])
                entry[kind + "_mask"] = out
        listed.append(entry)
        print(f"{p['name']}: {'image, masks' if 'cloth_mask' in entry else 'image (no label map)'}, keypoints")
    if not listed:
        sys.exit("no photo built: give at least one --repo checkout")
    manifest = {"format": "pointdrape-photo-set", "version": 1, "photos": listed,
                "source": "assets/devset/devset.json (see its comment for the licences)"}
    tmp = os.path.join(a.out, "photo_set.json.tmp")
    with open(tmp, "w") as f:
        json.dump(manifest, f, indent=1)
    os.replace(tmp, os.path.join(a.out, "photo_set.json"))
    print(f"{len(listed)} photos in {a.out}/photo_set.json")


if __name__ == "__main__":
    main()
