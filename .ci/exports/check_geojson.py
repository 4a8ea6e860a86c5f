"""Checks the GeoJSON the service exports (`Accept: application/geo+json`)
against RFC 7946, and round-trips it through the geojson package.

Usage: check_geojson.py FILE...

Every file: a FeatureCollection (RFC 7946 §3.3) whose members the geojson
package reads back into the same tree (`geojson.loads`, then `dumps` and
`json.loads` again give the input's JSON exactly) and calls valid
(`is_valid`); no `crs` member anywhere (§4: WGS 84 only); every position
two or three finite numbers, longitude in [-180, 180] and latitude in
[-90, 90] (§3.1.1, §4); every LineString two positions or more; every
Polygon's rings closed, four positions or more, the exterior ring
counter-clockwise and the holes clockwise (§3.1.6, the right-hand rule);
no NaN or infinity in the text (§1.4 of RFC 8259 allows none).

Exits 1 listing every problem, 2 on a usage error; on success prints one
line.
"""

import json
import math
import sys

import geojson

from findings import check, problems, report


def refuse_constant(name):
    raise ValueError(f"{name} is not JSON")


def signed_area(ring):
    """Twice the signed area of a closed ring in (lon, lat): positive when
    counter-clockwise (the shoelace formula)."""
    return sum(
        a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:])
    )


def check_position(where, p):
    if not check(
        isinstance(p, list) and len(p) in (2, 3), f"{where}: not a position: {p!r}"
    ):
        return
    if not check(
        all(isinstance(c, (int, float)) and math.isfinite(c) for c in p),
        f"{where}: not finite numbers: {p!r}",
    ):
        return
    check(-180.0 <= p[0] <= 180.0, f"{where}: longitude {p[0]} outside [-180, 180]")
    check(-90.0 <= p[1] <= 90.0, f"{where}: latitude {p[1]} outside [-90, 90]")


def check_line(where, line, minimum):
    if not check(isinstance(line, list), f"{where}: not an array"):
        return False
    check(len(line) >= minimum, f"{where}: {len(line)} positions, fewer than {minimum}")
    for i, p in enumerate(line):
        check_position(f"{where}[{i}]", p)
    return True


def check_geometry(where, g):
    if not check(isinstance(g, dict), f"{where}: not an object"):
        return
    check("crs" not in g, f"{where}: a crs member (RFC 7946 §4 has none)")
    kind = g.get("type")
    coordinates = g.get("coordinates")
    if kind == "Point":
        check_position(f"{where}.coordinates", coordinates)
    elif kind == "MultiPoint":
        check_line(f"{where}.coordinates", coordinates, 0)
    elif kind == "LineString":
        check_line(f"{where}.coordinates", coordinates, 2)
    elif kind == "MultiLineString":
        for i, line in enumerate(coordinates or []):
            check_line(f"{where}.coordinates[{i}]", line, 2)
    elif kind == "Polygon":
        check_polygon(f"{where}.coordinates", coordinates)
    elif kind == "MultiPolygon":
        for i, polygon in enumerate(coordinates or []):
            check_polygon(f"{where}.coordinates[{i}]", polygon)
    elif kind == "GeometryCollection":
        for i, member in enumerate(g.get("geometries") or []):
            check_geometry(f"{where}.geometries[{i}]", member)
    else:
        check(False, f"{where}: unknown geometry type {kind!r}")


def check_polygon(where, rings):
    if not check(isinstance(rings, list) and rings, f"{where}: no rings"):
        return
    for i, ring in enumerate(rings):
        at = f"{where}[{i}]"
        if not check_line(at, ring, 4):
            continue
        if len(ring) < 2 or not all(isinstance(p, list) for p in ring):
            continue
        check(ring[0] == ring[-1], f"{at}: not closed ({ring[0]} != {ring[-1]})")
        area = signed_area(ring)
        if i == 0:
            check(area > 0, f"{at}: the exterior ring is not counter-clockwise")
        else:
            check(area < 0, f"{at}: a hole is not clockwise")


def check_file(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    try:
        tree = json.loads(text, parse_constant=refuse_constant)
    except ValueError as e:
        check(False, f"{path}: not JSON: {e}")
        return
    if not check(
        isinstance(tree, dict) and tree.get("type") == "FeatureCollection",
        f"{path}: not a FeatureCollection",
    ):
        return
    check("crs" not in tree, f"{path}: a crs member (RFC 7946 §4 has none)")
    features = tree.get("features")
    if not check(isinstance(features, list) and features, f"{path}: no features"):
        return
    for i, feature in enumerate(features):
        where = f"{path}: features[{i}]"
        if not check(
            isinstance(feature, dict) and feature.get("type") == "Feature",
            f"{where}: not a Feature",
        ):
            continue
        check("crs" not in feature, f"{where}: a crs member")
        check(
            isinstance(feature.get("properties"), (dict, type(None))),
            f"{where}: properties neither an object nor null",
        )
        check_geometry(f"{where}.geometry", feature.get("geometry"))

    # The package rounds every coordinate to DEFAULT_PRECISION (6) decimal
    # places as it builds a geometry, about 0.1 m; at 17 places a binary64
    # coordinate is kept as it is, so the round trip must be exact.
    geojson.geometry.DEFAULT_PRECISION = 17
    read = geojson.loads(text)
    check(read.is_valid, f"{path}: the geojson package calls it invalid: {read.errors()}")
    again = json.loads(geojson.dumps(read))
    check(again == tree, f"{path}: the geojson package does not read it back as it is")
    return len(features)


def main(argv):
    if not argv or any(a.startswith("-") for a in argv):
        print(__doc__, file=sys.stderr)
        return 2
    features = 0
    for path in argv:
        features += check_file(path) or 0
    if report("check_geojson"):
        return 1
    print(f"geojson: {len(argv)} files, {features} features: RFC 7946, read back by geojson {geojson.__version__}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
