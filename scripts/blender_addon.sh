#!/usr/bin/env bash
# Builds the Blender extension zip of exporters/blender/relexport_blender (Blender 4.2+):
#
#   scripts/blender_addon.sh [OUT.zip]     # default: target/blender/relexport_blender-VERSION.zip
#
# Install it in Blender: Edit ▸ Preferences ▸ Get Extensions ▸ ▾ ▸ Install from Disk…, then use
# File ▸ Import ▸ relexport sequence (.json). The zip holds blender_manifest.toml, the Python
# files and the scene schema at its root and the wheels the manifest names (from
# $RELEXPORT_WHEELS, which scripts/setup.sh fills) under wheels/, in a fixed order with fixed
# timestamps (the same sources give the same zip).
set -euo pipefail
cd "$(dirname "$0")/.."
src=exporters/blender/relexport_blender
version=$(sed -n 's/^version = "\(.*\)"/\1/p' "$src/blender_manifest.toml")
out=${1:-target/blender/relexport_blender-$version.zip}
wheels=${RELEXPORT_WHEELS:-${RELEXPORT_CACHE:-$HOME/.cache/relexport}/wheels}
mkdir -p "$(dirname "$out")"
python3 - "$src" "$out" "$wheels" <<'PY'
import os, re, sys, tomllib, zipfile
src, out, wheels = sys.argv[1:4]
with open(os.path.join(src, "blender_manifest.toml"), "rb") as f:
    named = tomllib.load(f).get("wheels", [])
entries = [(f, os.path.join(src, f)) for f in sorted(os.listdir(src))
           if f.endswith((".py", ".toml", ".json"))]
for w in named:
    path = os.path.join(wheels, os.path.basename(w))
    if not re.fullmatch(r"\./wheels/[^/]+\.whl", w) or not os.path.isfile(path):
        sys.exit(f"blender_addon.sh: the manifest's wheel {w!r} is not in {wheels} (run scripts/setup.sh)")
    entries.append((w[2:], path))
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for name, path in entries:
        info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        info.external_attr = 0o644 << 16
        with open(path, "rb") as fh:
            z.writestr(info, fh.read())
os.replace(tmp, out)
print(out)
PY
