#!/usr/bin/env bash
# ctest case (label browser): a report of a simulated tracker calibration is well-formed
# XHTML, loads nothing over the network, and renders in headless Chromium to a PNG that
# is not blank, with no error logged by the page. Usage: report_browser_test.sh ALCAL
set -euo pipefail
alcal=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$alcal" perturb --seed 4 --sigma-a 1 --sigma-d 1 --sigma-alpha 0.3 --sigma-offset 0.3 --out true.toml >/dev/null
cat >cell.toml <<'CELL'
[sensor]
xyz_mm = [2500.0, -1200.0, 900.0]
quat_wxyz = [0.6, 0.2, -0.3, 0.714142842854285]
[[target]]
id = 0
offset_mm = [40.0, 10.0, 30.0]
CELL
"$alcal" sample --n 60 --seed 1 --label --true-robot true.toml --noise-pos 0.02 --cell cell.toml --out log.csv
"$alcal" identify --measurements log.csv --out id.toml --cell-out found.toml --report report.html >/dev/null
python3 - report.html <<'PY'
import re, sys, xml.etree.ElementTree as ET
text = open(sys.argv[1]).read()
ET.fromstring(text.split("\n", 1)[1])  # well-formed (after the DOCTYPE line)
bad = re.findall(r'(?:src|href)\s*=\s*"(?:https?:)?//[^"]*"', text)
assert not bad, f"the report loads from the network: {bad}"
assert "<script" not in text, "the report carries a script"
PY
browser=$(command -v chromium || command -v chromium-browser) || {
  echo "report_browser_test: chromium is missing (run tools/install-deps)" >&2; exit 1; }
# A fresh profile, no GPU, no sandbox (CI runs as root); the page's console goes to stderr.
timeout 120 "$browser" --headless --no-sandbox --disable-gpu --user-data-dir="$work/profile" \
  --enable-logging=stderr --v=0 --window-size=1200,3000 --screenshot="$work/report.png" \
  "file://$work/report.html" >"$work/browser.log" 2>&1 || { cat "$work/browser.log" >&2; exit 1; }
if grep -E 'CONSOLE.*(Uncaught|Error|error)' "$work/browser.log"; then
  echo "report_browser_test: the page logged an error" >&2; exit 1
fi
python3 - "$work/report.png" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, width, height = 8, b"", 0, 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    chunk = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        width, height = struct.unpack(">II", chunk[:8])
    elif kind == b"IDAT":
        idat += chunk
    pos += 12 + n
raw = zlib.decompress(idat)
# Not blank: more than a few distinct byte values among the pixels (filter bytes aside).
distinct = len(set(raw[1:200000]))
assert width >= 800 and height >= 800, (width, height)
assert distinct > 20, f"the screenshot looks blank ({distinct} distinct byte values)"
print(f"report_browser_test: {width}x{height} PNG, {distinct} distinct byte values")
PY
