#!/usr/bin/env bash
# Builds the Blender extension zip of exporters/blender/relexport_blender (Blender 4.2+):
#
#   scripts/blender_addon.sh [OUT.zip]     # default: target/blender/relexport_blender-VERSION.zip
#
# Install it in Blender: Edit ▸ Preferences ▸ Get Extensions ▸ ▾ ▸ Install from Disk…, then use
# File ▸ Import ▸ relexport sequence (.json). The zip holds blender_manifest.toml and the Python
# files at its root, in a fixed order with fixed timestamps (the same sources give the same zip).
set -euo pipefail
cd "$(dirname "$0")/.."
src=exporters/blender/relexport_blender
version=$(sed -n 's/^version = "\(.*\)"/\1/p' "$src/blender_manifest.toml")
out=${1:-target/blender/relexport_blender-$version.zip}
mkdir -p "$(dirname "$out")"
python3 - "$src" "$out" <<'PY'
import os, sys, zipfile
src, out = sys.argv[1], sys.argv[2]
files = sorted(f for f in os.listdir(src) if f.endswith((".py", ".toml")))
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for f in files:
        info = zipfile.ZipInfo(f, date_time=(2026, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        info.external_attr = 0o644 << 16
        with open(os.path.join(src, f), "rb") as fh:
            z.writestr(info, fh.read())
os.replace(tmp, out)
print(out)
PY
