#!/bin/bash
# Builds the Debian package from a configured and built tree, unpacks it into a scratch root
# (dpkg -x) and runs the unpacked binary from there: --version, body-info --json (which must read
# the package's own assets, not the source tree's) and a headless render (EGL). Checks the
# control file (version, Depends) and the MIME type and .desktop file it installs.
# Usage: test_deb.sh BUILD_DIR EXPECTED_VERSION [CPACK]
set -euo pipefail
build=$1
version=$2
cpack=${3:-cpack}
scratch=$(mktemp -d "${TMPDIR:-/tmp}/pd_test_deb.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# 1. The package, written into the scratch folder (the build tree is left as it is).
"$cpack" --config "$build/CPackConfig.cmake" -G DEB -B "$scratch/out" > "$scratch/cpack.log" 2>&1 ||
  { cat "$scratch/cpack.log"; fail "cpack failed"; }
deb=$(ls "$scratch"/out/pointdrape_*.deb)
[ "$(basename "$deb")" = "pointdrape_${version}_$(dpkg --print-architecture).deb" ] || fail "package file name $(basename "$deb")"
echo "package: $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB"

# 2. The control file: the project's version; Depends from dpkg-shlibdeps (libtorch, OpenCV,
#    GLFW, ...) plus libgl1; every package named there is a real package (installed here).
control=$(dpkg-deb -f "$deb")
echo "$control" | grep -E '^(Version|Depends|Recommends|Installed-Size):'
[ "$(dpkg-deb -f "$deb" Version)" = "$version" ] || fail "Version is not $version"
depends=$(dpkg-deb -f "$deb" Depends)
for want in libtorch1.13 libglfw3 libgl1 libegl1 libopencv-core406 libopencv-imgcodecs406 libc6 libstdc++6; do
  case ", $depends," in *", $want "* | *", $want,"*) ;; *) fail "Depends lacks $want: $depends" ;; esac
done
for pkg in $(echo "$depends" | tr ',' '\n' | sed -E 's/\(.*\)//; s/\|.*//; s/ //g'); do
  dpkg-query -W -f='${Status}\n' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
    fail "Depends names $pkg, which is not an installed package here"
done

# 3. Its files.
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/pointdrape ./usr/share/pointdrape/assets/body/default.npz ./usr/share/pointdrape/assets/poses/presets.json \
         ./usr/share/applications/pointdrape.desktop ./usr/share/mime/packages/pointdrape.xml \
         ./usr/share/icons/hicolor/256x256/apps/pointdrape.png; do
  echo "$contents" | grep -q " $f\$" || fail "package lacks $f"
done

# 4. Unpacked into a scratch root and run from there, with the source tree's assets out of reach
#    of the environment.
root="$scratch/root"
dpkg -x "$deb" "$root"
bin="$root/usr/bin/pointdrape"
unset POINTDRAPE_ASSETS
export XDG_STATE_HOME="$scratch/state"
[ "$("$bin" --version)" = "pointdrape $version" ] || fail "--version: $("$bin" --version)"
info=$("$bin" body-info --json)
python3 - "$info" "$root" "$version" <<'PY' || fail "body-info --json: $info"
import json, os, sys
j = json.loads(sys.argv[1])
root = os.path.realpath(sys.argv[2])
assert os.path.realpath(j["path"]) == os.path.join(root, "usr/share/pointdrape/assets/body/default.npz"), j["path"]
assert j["vertices"] > 1000 and j["faces"] > 1000 and j["joints"] == 24, j
assert j["pointdrape_version"] == sys.argv[3], j
PY
png="$scratch/render.png"
"$bin" render --preset walk --size 160x200 --out "$png" > "$scratch/render.log" 2>&1 ||
  { cat "$scratch/render.log"; fail "headless render failed"; }
python3 - "$png" <<'PY' || fail "render output"
# Decodes the PNG (8-bit RGB/RGBA, no interlace) and checks its size and that a body is drawn: the
# centre differs from the corners' background.
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n"
pos, idat, hdr = 8, b"", None
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    if kind == b"IHDR": hdr = struct.unpack(">IIBBBBB", data[pos + 8:pos + 21])
    if kind == b"IDAT": idat += data[pos + 8:pos + 8 + n]
    pos += 12 + n
w, h, depth, ctype, _, _, interlace = hdr
assert (w, h) == (160, 200) and depth == 8 and ctype in (2, 6) and interlace == 0, hdr
bpp = 3 if ctype == 2 else 4
raw, rows, prev = zlib.decompress(idat), [], bytearray(w * bpp)
for y in range(h):
    f, line = raw[y * (w * bpp + 1)], bytearray(raw[y * (w * bpp + 1) + 1:(y + 1) * (w * bpp + 1)])
    for i in range(len(line)):
        a = line[i - bpp] if i >= bpp else 0
        b, c = prev[i], prev[i - bpp] if i >= bpp else 0
        p = a + b - c
        pred = [0, a, b, (a + b) // 2, a if abs(p - a) <= abs(p - b) and abs(p - a) <= abs(p - c) else (b if abs(p - b) <= abs(p - c) else c)][f]
        line[i] = (line[i] + pred) & 255
    rows.append(line)
    prev = line
px = lambda x, y: tuple(rows[y][x * bpp:x * bpp + 3])
bg = px(2, 2)
body = sum(max(abs(u - v) for u, v in zip(px(x, y), bg)) > 30 for y in range(60, 140) for x in range(60, 100))
assert body > 0.3 * 80 * 40, f"only {body} of 3200 centre pixels differ from the background {bg}"
print(f"render: {w}x{h}, {body}/3200 centre pixels on the body")
PY

# 5. The MIME type: a session.json (by name, and by content under another name) is
#    application/x-pointdrape-session once the package's definition is in a MIME database.
if command -v update-mime-database > /dev/null; then
  mkdir -p "$scratch/mime/packages"
  cp "$root/usr/share/mime/packages/pointdrape.xml" "$scratch/mime/packages/"
  # update-mime-database exits 0 on a file it cannot parse: its message is the failure.
  umd=$(update-mime-database "$scratch/mime" 2>&1 || true)
  if echo "$umd" | grep -qi "failed\|error"; then fail "update-mime-database rejects pointdrape.xml: $umd"; fi
  grep -q "application/x-pointdrape-session:session.json" "$scratch/mime/globs2" || fail "no session.json glob"
  grep -q "pointdrape-fit-session" "$scratch/mime/magic" || fail "no magic for the session format"
fi
grep -q '^MimeType=application/x-pointdrape-session;' "$root/usr/share/applications/pointdrape.desktop" || fail ".desktop MimeType"
grep -q '^Exec=pointdrape %f' "$root/usr/share/applications/pointdrape.desktop" || fail ".desktop Exec"
echo "PASS"
