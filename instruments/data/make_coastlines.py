"""Make coastlines_110m.json, the offline map's coastlines (instruments/geo.py), once.

    npm pack world-atlas@2.0.2 && tar xzf world-atlas-2.0.2.tgz
    python instruments/data/make_coastlines.py package/land-110m.json

Source: Natural Earth's 1:110m land polygons (public domain, naturalearthdata.com), as
packaged in TopoJSON by the npm package world-atlas 2.0.2 (ISC licence). The land object's
arcs are its coastlines: each arc is decoded (quantised, delta-encoded positions through the
file's transform) into a polyline and written as [[lat, lon], ...] in hundredths of a degree.
"""
from __future__ import annotations

import json
import os
import sys


def arcs_lat_lon(topo: dict) -> list[list[list[int]]]:
    (sx, sy), (tx, ty) = topo["transform"]["scale"], topo["transform"]["translate"]
    out = []
    for arc in topo["arcs"]:
        x = y = 0
        line = []
        for dx, dy in arc:
            x, y = x + dx, y + dy
            lon, lat = x * sx + tx, y * sy + ty
            line.append([round(lat * 100), round(lon * 100)])
        if len(line) >= 2:
            out.append(line)
    return out


def main(src: str) -> None:
    with open(src) as fh:
        topo = json.load(fh)
    lines = arcs_lat_lon(topo)
    dst = os.path.join(os.path.dirname(os.path.abspath(__file__)), "coastlines_110m.json")
    with open(dst, "w") as fh:
        json.dump({"source": "Natural Earth 1:110m land (public domain) via world-atlas 2.0.2",
                   "units": "hundredths of a degree, [lat, lon]", "lines": lines}, fh,
                  separators=(",", ":"))
    print(f"{dst}: {len(lines)} lines, {sum(map(len, lines))} points, "
          f"{os.path.getsize(dst):,} bytes")


if __name__ == "__main__":
    main(sys.argv[1])
