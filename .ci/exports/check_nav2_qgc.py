"""Checks the Nav2 (ROS 2) messages and the QGroundControl plans the service
exports.

Usage: check_nav2_qgc.py [--nav2-json FILE --nav2-yaml FILE]... [--qgc FILE]...

--nav2-json FILE --nav2-yaml FILE: one message, as `Accept:
application/vnd.nav2.*+json` and `+yaml` return it, the n-th --nav2-json
paired with the n-th --nav2-yaml. The YAML is read as `ros2 topic pub` and
`ros2 action send_goal` read it (PyYAML's safe_load) and must give the
JSON's tree exactly: the same members, the same types (an integer stays an
integer, a float a float), every float the same bits. The message is told
by its members: a nav_msgs/msg/Path (header, poses), a
nav2_msgs/action/FollowWaypoints goal (number_of_loops, goal_index,
poses) or a nav2_msgs/action/FollowGPSWaypoints goal (number_of_loops,
goal_index, gps_poses); no other member may appear, since ROS refuses a
field its message does not have. Every header has a zero stamp and a
non-empty frame_id, every position finite numbers, every orientation a
unit quaternion about the up axis; GPS poses have latitude and longitude in
range and a finite yaw (2 atan2(z, w)), the GPS waypoint demo's
`waypoints` (latitude, longitude, yaw) following from them.

--qgc FILE: one QGroundControl plan, as `Accept:
application/vnd.qgroundcontrol.plan+json` returns it: fileType Plan,
version 1, mission version 2 for a ground rover (vehicleType 10), every
item a SimpleItem MAV_CMD_NAV_WAYPOINT (16) in
MAV_FRAME_GLOBAL_RELATIVE_ALT (3) with seven params, finite latitude and
longitude in range, doJumpId 1, 2, ...; the geofence version 2 with one
inclusion polygon of [lat, lon] pairs, clockwise as QGroundControl's
isClockwise has it (sum of (lon2 - lon1)(lat2 + lat1) > 0), simple (no two
edges meeting but neighbours), and every item inside it (even-odd rule in
latitude and longitude); rally points version 2 or 3.

Exits 1 listing every problem, 2 on a usage error; on success prints one
line.
"""

import json
import math
import sys

import yaml

import findings
from findings import check, problems, report


def usage(message):
    findings.usage("check_nav2_qgc", __doc__, message)


def parse_args(argv):
    jsons, yamls, plans = [], [], []
    it = iter(argv)
    for arg in it:
        if arg in ("--nav2-json", "--nav2-yaml", "--qgc"):
            value = next(it, None)
            if value is None:
                usage(f"{arg} needs a file")
            {"--nav2-json": jsons, "--nav2-yaml": yamls, "--qgc": plans}[arg].append(value)
        elif arg in ("-h", "--help"):
            print(__doc__)
            sys.exit(0)
        else:
            usage(f"unexpected argument {arg!r}")
    if len(jsons) != len(yamls):
        usage(f"{len(jsons)} --nav2-json for {len(yamls)} --nav2-yaml: give them in pairs")
    if not jsons and not plans:
        usage("nothing to check")
    return list(zip(jsons, yamls)), plans


def load(path, reader):
    try:
        with open(path, encoding="utf-8") as f:
            return reader(f)
    except (OSError, ValueError, yaml.YAMLError) as e:
        problems.append(f"{path}: cannot read: {e}")
        return None


def read_json(f):
    def no_repeats(pairs):
        keys = [k for k, _ in pairs]
        if len(set(keys)) != len(keys):
            raise ValueError(f"repeated member among {keys}")
        return dict(pairs)

    def no_constant(name):
        raise ValueError(f"{name} is not JSON")

    return json.load(f, object_pairs_hook=no_repeats, parse_constant=no_constant)


def same(a, b, where):
    """Whether two trees are equal member for member, type for type, float
    bit for bit; reports the first difference under `where`."""
    if type(a) is not type(b):
        return check(False, f"{where}: {type(a).__name__} {a!r} in the YAML, {type(b).__name__} {b!r} in the JSON")
    if isinstance(a, dict):
        if not check(list(a) == list(b), f"{where}: members {list(a)} in the YAML, {list(b)} in the JSON"):
            return False
        return all(same(a[k], b[k], f"{where}.{k}") for k in a)
    if isinstance(a, list):
        if not check(len(a) == len(b), f"{where}: {len(a)} items in the YAML, {len(b)} in the JSON"):
            return False
        return all(same(x, y, f"{where}[{i}]") for i, (x, y) in enumerate(zip(a, b)))
    if isinstance(a, float):
        return check(a.hex() == b.hex(), f"{where}: {a!r} in the YAML, {b!r} in the JSON")
    return check(a == b, f"{where}: {a!r} in the YAML, {b!r} in the JSON")


def members(value, names, where):
    return check(
        isinstance(value, dict) and list(value) == names,
        f"{where}: members {list(value) if isinstance(value, dict) else value!r}, expected {names}",
    )


def finite(value, where):
    return check(
        isinstance(value, float) and math.isfinite(value),
        f"{where}: {value!r} is not a finite float",
    )


def whole(value, where):
    return check(
        isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**32,
        f"{where}: {value!r} is not a uint32",
    )


def header(value, where):
    if not members(value, ["stamp", "frame_id"], where):
        return None
    stamp = value["stamp"]
    if members(stamp, ["sec", "nanosec"], f"{where}.stamp"):
        check(stamp["sec"] == 0 and stamp["nanosec"] == 0, f"{where}.stamp: {stamp} is not zero")
        whole(stamp["sec"], f"{where}.stamp.sec")
        whole(stamp["nanosec"], f"{where}.stamp.nanosec")
    frame_id = value["frame_id"]
    check(isinstance(frame_id, str) and frame_id, f"{where}.frame_id: {frame_id!r} is not a frame")
    return frame_id


def orientation(value, where):
    """The yaw of a unit quaternion about up, or None."""
    if not members(value, ["x", "y", "z", "w"], where):
        return None
    if not all(finite(value[c], f"{where}.{c}") for c in "xyzw"):
        return None
    x, y, z, w = (value[c] for c in "xyzw")
    check(x == 0.0 and y == 0.0, f"{where}: ({x}, {y}) turns about a horizontal axis")
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    check(abs(norm - 1.0) < 1e-12, f"{where}: |q| = {norm!r}, not 1")
    return 2.0 * math.atan2(z, w)


def pose_stamped(value, where, frame_id):
    if not members(value, ["header", "pose"], where):
        return
    got = header(value["header"], f"{where}.header")
    check(frame_id is None or got == frame_id, f"{where}.header.frame_id: {got!r}, the path's is {frame_id!r}")
    pose = value["pose"]
    if members(pose, ["position", "orientation"], f"{where}.pose"):
        position = pose["position"]
        if members(position, ["x", "y", "z"], f"{where}.pose.position"):
            for c in "xyz":
                finite(position[c], f"{where}.pose.position.{c}")
            check(position["z"] == 0.0, f"{where}.pose.position.z: {position['z']!r}, not 0")
        orientation(pose["orientation"], f"{where}.pose.orientation")


def goal_start(doc, where):
    whole(doc["number_of_loops"], f"{where}.number_of_loops")
    whole(doc["goal_index"], f"{where}.goal_index")
    check(doc["number_of_loops"] == 0, f"{where}.number_of_loops: {doc['number_of_loops']}, not 0")
    check(doc["goal_index"] == 0, f"{where}.goal_index: {doc['goal_index']}, not 0")


def nav2(json_path, yaml_path):
    """Checks one pair; returns (kind, poses) or None."""
    from_json = load(json_path, read_json)
    from_yaml = load(yaml_path, yaml.safe_load)
    if from_json is None or from_yaml is None:
        return None
    where = json_path
    if not same(from_yaml, from_json, yaml_path):
        return None
    doc = from_json
    if isinstance(doc, dict) and "gps_poses" in doc:
        kind, names = "FollowGPSWaypoints", ["number_of_loops", "goal_index", "gps_poses"]
    elif isinstance(doc, dict) and "header" in doc:
        kind, names = "Path", ["header", "poses"]
    else:
        kind, names = "FollowWaypoints", ["number_of_loops", "goal_index", "poses"]
    if not members(doc, names, where):
        return None
    poses = doc[names[-1]]
    if not check(isinstance(poses, list), f"{where}.{names[-1]}: not a list"):
        return None
    if kind == "Path":
        frame_id = header(doc["header"], f"{where}.header")
        for i, p in enumerate(poses):
            pose_stamped(p, f"{where}.poses[{i}]", frame_id)
    elif kind == "FollowWaypoints":
        goal_start(doc, where)
        for i, p in enumerate(poses):
            pose_stamped(p, f"{where}.poses[{i}]", None)
    else:
        goal_start(doc, where)
        demo = []
        for i, p in enumerate(poses):
            at = f"{where}.gps_poses[{i}]"
            if not members(p, ["position", "orientation"], at):
                continue
            position = p["position"]
            if not members(position, ["latitude", "longitude", "altitude"], f"{at}.position"):
                continue
            lat, lon, alt = position["latitude"], position["longitude"], position["altitude"]
            if finite(lat, f"{at}.position.latitude") and finite(lon, f"{at}.position.longitude"):
                check(-90.0 <= lat <= 90.0, f"{at}.position.latitude: {lat} out of range")
                check(-180.0 <= lon <= 180.0, f"{at}.position.longitude: {lon} out of range")
            check(alt == 0.0 and isinstance(alt, float), f"{at}.position.altitude: {alt!r}, not 0.0")
            yaw = orientation(p["orientation"], f"{at}.orientation")
            if yaw is not None:
                demo.append({"latitude": lat, "longitude": lon, "yaw": yaw})
        # The demo's file, made of the goal, reads back the same.
        text = yaml.safe_dump({"waypoints": demo}, default_flow_style=False)
        check(yaml.safe_load(text) == {"waypoints": demo}, f"{where}: demo waypoints do not round-trip")
    return kind, len(poses)


def clockwise(polygon):
    """QGroundControl's isClockwise over [lat, lon] pairs."""
    n = len(polygon)
    total = 0.0
    for i in range(n):
        (lat1, lon1), (lat2, lon2) = polygon[i], polygon[(i + 1) % n]
        total += (lon2 - lon1) * (lat2 + lat1)
    return total > 0.0


class Bands:
    """The edges of a polygon binned by latitude, so that a point meets
    only the edges of its band: the even-odd test and the simplicity check
    in about n log n rather than n squared."""

    def __init__(self, polygon, count):
        self.polygon = polygon
        n = len(polygon)
        lats = [p[0] for p in polygon]
        self.lo, hi = min(lats), max(lats)
        self.count = max(1, count)
        self.width = (hi - self.lo) / self.count or 1.0
        self.bands = [[] for _ in range(self.count)]
        for i in range(n):
            a, b = polygon[i][0], polygon[(i + 1) % n][0]
            for band in range(self.band(min(a, b)), self.band(max(a, b)) + 1):
                self.bands[band].append(i)

    def band(self, lat):
        return min(self.count - 1, max(0, int((lat - self.lo) / self.width)))

    def edge(self, i):
        n = len(self.polygon)
        return self.polygon[i], self.polygon[(i + 1) % n]

    def inside(self, lat, lon):
        """Even-odd: crossings of a ray from the point towards +lon."""
        odd = False
        for i in self.bands[self.band(lat)]:
            (alat, alon), (blat, blon) = self.edge(i)
            if (alat > lat) != (blat > lat):
                at = alon + (lat - alat) / (blat - alat) * (blon - alon)
                if lon < at:
                    odd = not odd
        return odd

    def meeting(self):
        """A pair of edges, not neighbours, that meet; or None."""
        n = len(self.polygon)

        def side(a, b, c):
            v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            return (v > 0) - (v < 0)

        def box(i):
            (a, b) = self.edge(i)
            return min(a[1], b[1]), max(a[1], b[1])

        for edges in self.bands:
            edges = sorted(edges, key=lambda i: box(i)[0])
            for x, i in enumerate(edges):
                reach = box(i)[1]
                for j in edges[x + 1:]:
                    if box(j)[0] > reach:
                        break
                    if abs(i - j) in (1, n - 1):
                        continue
                    a, b = self.edge(i)
                    c, d = self.edge(j)
                    if side(a, b, c) != side(a, b, d) and side(c, d, a) != side(c, d, b):
                        return min(i, j), max(i, j)
        return None


def coordinate(value):
    return isinstance(value, float) and math.isfinite(value) or (isinstance(value, int) and not isinstance(value, bool))


def qgc(path):
    """Checks one plan; returns (items, fence vertices) or None."""
    doc = load(path, read_json)
    if doc is None:
        return None
    where = path
    if not members(doc, ["fileType", "geoFence", "groundStation", "mission", "rallyPoints", "version"], where):
        return None
    check(doc["fileType"] == "Plan", f"{where}.fileType: {doc['fileType']!r}, not Plan")
    check(doc["version"] == 1, f"{where}.version: {doc['version']!r}, not 1")
    check(isinstance(doc["groundStation"], str), f"{where}.groundStation: not a string")
    rally = doc["rallyPoints"]
    if members(rally, ["points", "version"], f"{where}.rallyPoints"):
        check(rally["version"] in (2, 3), f"{where}.rallyPoints.version: {rally['version']!r}")
        check(isinstance(rally["points"], list), f"{where}.rallyPoints.points: not a list")

    mission = doc["mission"]
    items = []
    if isinstance(mission, dict):
        for key in ("version", "vehicleType", "firmwareType", "items", "plannedHomePosition"):
            check(key in mission, f"{where}.mission: no {key}")
        check(mission.get("version") == 2, f"{where}.mission.version: {mission.get('version')!r}, not 2")
        check(mission.get("vehicleType") == 10, f"{where}.mission.vehicleType: {mission.get('vehicleType')!r}, not 10 (ground rover)")
        check(isinstance(mission.get("firmwareType"), int), f"{where}.mission.firmwareType: not a MAV_AUTOPILOT")
        home = mission.get("plannedHomePosition")
        check(
            isinstance(home, list) and len(home) == 3 and all(coordinate(c) for c in home),
            f"{where}.mission.plannedHomePosition: {home!r} is not [lat, lon, alt]",
        )
        for i, item in enumerate(mission.get("items") or []):
            at = f"{where}.mission.items[{i}]"
            if not check(isinstance(item, dict), f"{at}: not an object"):
                continue
            check(item.get("type") == "SimpleItem", f"{at}.type: {item.get('type')!r}")
            check(item.get("command") == 16, f"{at}.command: {item.get('command')!r}, not 16")
            check(item.get("frame") == 3, f"{at}.frame: {item.get('frame')!r}, not 3")
            check(item.get("autoContinue") is True, f"{at}.autoContinue: {item.get('autoContinue')!r}")
            check(item.get("doJumpId") == i + 1, f"{at}.doJumpId: {item.get('doJumpId')!r}, not {i + 1}")
            params = item.get("params")
            if not check(isinstance(params, list) and len(params) == 7, f"{at}.params: {params!r} is not seven params"):
                continue
            check(all(p is None or coordinate(p) for p in params), f"{at}.params: {params!r} holds a non-number")
            lat, lon = params[4], params[5]
            if check(coordinate(lat) and coordinate(lon), f"{at}.params: latitude {lat!r}, longitude {lon!r}"):
                ok = check(-90.0 <= lat <= 90.0, f"{at}: latitude {lat} out of range")
                ok = check(-180.0 <= lon <= 180.0, f"{at}: longitude {lon} out of range") and ok
                if ok:
                    items.append((lat, lon))
    else:
        check(False, f"{where}.mission: not an object")

    fence = doc["geoFence"]
    vertices = 0
    if members(fence, ["circles", "polygons", "version"], f"{where}.geoFence"):
        check(fence["version"] == 2, f"{where}.geoFence.version: {fence['version']!r}, not 2")
        polygons = fence["polygons"]
        if check(isinstance(polygons, list) and len(polygons) == 1, f"{where}.geoFence.polygons: not one polygon"):
            at = f"{where}.geoFence.polygons[0]"
            polygon = polygons[0]
            if members(polygon, ["inclusion", "polygon", "version"], at):
                check(polygon["inclusion"] is True, f"{at}.inclusion: not true")
                check(polygon["version"] == 1, f"{at}.version: {polygon['version']!r}, not 1")
                points = polygon["polygon"]
                if check(
                    isinstance(points, list)
                    and len(points) >= 3
                    and all(isinstance(p, list) and len(p) == 2 and all(coordinate(c) for c in p) for p in points),
                    f"{at}.polygon: not three or more [lat, lon] pairs",
                ):
                    points = [(float(p[0]), float(p[1])) for p in points]
                    vertices = len(points)
                    check(clockwise(points), f"{at}.polygon: counter-clockwise (QGroundControl's isClockwise is false)")
                    bands = Bands(points, int(math.sqrt(len(points))) + 1)
                    meet = bands.meeting()
                    check(meet is None, f"{at}.polygon: edges {meet} meet, the polygon is not simple")
                    outside = [i for i, (lat, lon) in enumerate(items) if not bands.inside(lat, lon)]
                    check(not outside, f"{at}: {len(outside)} items outside the fence, the first {outside[:5]}")
    return len(items), vertices


def main():
    pairs, plans = parse_args(sys.argv[1:])
    kinds = []
    for json_path, yaml_path in pairs:
        result = nav2(json_path, yaml_path)
        if result is not None:
            kinds.append(f"{result[0]} ({result[1]} poses)")
    fences = []
    for path in plans:
        result = qgc(path)
        if result is not None:
            fences.append(f"{result[0]} items in a {result[1]}-vertex fence")
    if report("check_nav2_qgc"):
        sys.exit(1)
    print(
        f"check_nav2_qgc: {len(pairs)} Nav2 messages, YAML as JSON: {', '.join(kinds) or 'none'}; "
        f"{len(plans)} QGroundControl plans: {', '.join(fences) or 'none'}"
    )


if __name__ == "__main__":
    main()
