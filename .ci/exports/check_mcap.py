"""Checks the MCAP recordings the service exports (`Accept:
application/x-mcap`) with the mcap package's reader, as Foxglove would read
them.

Usage: check_mcap.py [--plan FILE]... [--simulation FILE --expect-samples N]...
                     [--geographic | --local]

--plan FILE: a plan's recording.
--simulation FILE --expect-samples N: a simulated run's recording, with the
N robot samples the run returned.
--geographic, --local: every recording must be placed on the Earth (have
the map channels), or must not; by default a recording is geographic when
its `patrol` metadata record names an origin.

Every recording: a summary with statistics; exactly the expected channels,
each JSON (`json`) with its Foxglove schema by name in `jsonschema`, the
schema's title its name; chunk CRCs valid; one message on each static topic
(/boundary, /waypoints, /scene) logged at 0, N on each robot topic
(/robot/pose, and /robot/fix when geographic), as many read as the
statistics count; log times non-decreasing in file order, each message's
publish time its log time and its timestamp (sec, nsec) its log time; every
message a JSON object without NaN or infinity that its schema describes
(types, required members, no member the schema does not name); the GeoJSON
messages RFC 7946 FeatureCollections, their positions [lon, lat] in range,
each LineString two positions or more and the boundary's closed; every
LocationFix's latitude in [-90, 90] and longitude in [-180, 180]; every
pose's orientation a unit quaternion.

Exits 1 listing every problem, 2 on a usage error; on success prints one
line.
"""

import json
import math
import sys

from mcap.reader import make_reader

import findings
from findings import check, problems, report

METADATA = "patrol"
STATIC = {
    "/boundary": "foxglove.GeoJSON",
    "/waypoints": "foxglove.GeoJSON",
    "/scene": "foxglove.SceneUpdate",
}
GEOGRAPHIC = {"/boundary", "/waypoints", "/robot/fix"}
ROBOT = {
    "/robot/pose": "foxglove.PoseInFrame",
    "/robot/fix": "foxglove.LocationFix",
}


def usage(message):
    findings.usage("check_mcap", __doc__, message)


def parse_args(argv):
    """[(path, expected samples or None for a plan)], and True, False or
    None for --geographic, --local or neither."""
    recordings, placed = [], None
    it = iter(argv)
    for arg in it:
        if arg in ("--plan", "--simulation", "--expect-samples"):
            value = next(it, None)
            if value is None:
                usage(f"{arg} needs a value")
            if arg == "--plan":
                recordings.append((value, None))
            elif arg == "--simulation":
                recordings.append((value, -1))
            else:
                if not recordings or recordings[-1][1] != -1:
                    usage("--expect-samples follows the --simulation it counts")
                try:
                    n = int(value)
                except ValueError:
                    usage(f"--expect-samples takes a count, not {value!r}")
                if n < 0:
                    usage(f"--expect-samples takes a count, not {value!r}")
                recordings[-1] = (recordings[-1][0], n)
        elif arg in ("--geographic", "--local"):
            if placed is not None:
                usage("give one of --geographic and --local")
            placed = arg == "--geographic"
        elif arg in ("-h", "--help"):
            print(__doc__)
            sys.exit(0)
        else:
            usage(f"unexpected argument {arg!r}")
    if not recordings:
        usage("nothing to check")
    for path, n in recordings:
        if n == -1:
            usage(f"--simulation {path} needs --expect-samples N")
    return recordings, placed


def refuse_constant(name):
    raise ValueError(f"{name} is not JSON")


def parse_json(text):
    return json.loads(text, parse_constant=refuse_constant)


def conforms(value, schema, where):
    """Whether `value` is what `schema` describes, for the parts of JSON
    Schema that Foxglove's schemas use; members the schema does not name
    are refused too, so that a misspelt one fails."""
    if "oneOf" in schema:
        return check(
            any(o.get("const") == value and type(value) is int for o in schema["oneOf"]),
            f"{where}: {value!r} is none of {schema.get('title')}",
        )
    kind = schema.get("type")
    if kind == "object":
        if not check(isinstance(value, dict), f"{where}: not an object"):
            return False
        ok = True
        for name in schema.get("required", []):
            ok &= check(name in value, f"{where}: `{name}` is missing")
        properties = schema.get("properties", {})
        for name, member in value.items():
            if check(name in properties, f"{where}: `{name}` is not in the schema"):
                ok &= conforms(member, properties[name], f"{where}.{name}")
            else:
                ok = False
        return ok
    if kind == "array":
        if not check(isinstance(value, list), f"{where}: not an array"):
            return False
        n = len(value)
        ok = check(schema.get("minItems", 0) <= n <= schema.get("maxItems", n), f"{where}: {n} items")
        for i, item in enumerate(value):
            ok &= conforms(item, schema["items"], f"{where}[{i}]")
        return ok
    if kind == "string":
        return check(isinstance(value, str), f"{where}: not a string")
    if kind == "boolean":
        return check(isinstance(value, bool), f"{where}: not a boolean")
    if kind == "number":
        return check(isinstance(value, (int, float)) and not isinstance(value, bool), f"{where}: not a number")
    if kind == "integer":
        return check(
            type(value) is int
            and schema.get("minimum", value) <= value <= schema.get("maximum", value),
            f"{where}: {value!r} is not an integer in range",
        )
    return check(False, f"{where}: the check knows no schema type {kind!r}")


def check_position(position, where):
    if not check(
        isinstance(position, list)
        and len(position) == 2
        and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in position),
        f"{where}: {position!r} is not a position [lon, lat]",
    ):
        return
    lon, lat = position
    check(-180 <= lon <= 180 and -90 <= lat <= 90, f"{where}: [lon, lat] = {position} is out of range")


def check_geojson(message, topic, where):
    try:
        collection = parse_json(message["geojson"])
    except (TypeError, ValueError) as e:
        check(False, f"{where}: the geojson string is not JSON: {e}")
        return
    if not check(
        isinstance(collection, dict) and collection.get("type") == "FeatureCollection"
        and isinstance(collection.get("features"), list),
        f"{where}: not a GeoJSON FeatureCollection",
    ):
        return
    features = collection["features"]
    check(features, f"{where}: no features")
    for i, feature in enumerate(features):
        at = f"{where} feature {i}"
        geometry = feature.get("geometry") if isinstance(feature, dict) else None
        if not check(
            feature.get("type") == "Feature" and isinstance(geometry, dict)
            and isinstance(feature.get("properties"), (dict, type(None))),
            f"{at}: not a Feature with a geometry",
        ):
            continue
        kind, coordinates = geometry.get("type"), geometry.get("coordinates")
        if kind == "Point":
            check_position(coordinates, at)
        elif kind == "LineString":
            if not check(
                isinstance(coordinates, list) and len(coordinates) >= 2,
                f"{at}: a LineString needs two positions or more",
            ):
                continue
            for j, position in enumerate(coordinates):
                check_position(position, f"{at} position {j}")
            if topic == "/boundary":
                check(coordinates[0] == coordinates[-1], f"{at}: the boundary is not closed")
        else:
            check(False, f"{at}: unexpected geometry {kind!r}")


def check_timestamp(message, log_time, where):
    stamp = message.get("timestamp")
    if isinstance(stamp, dict) and isinstance(stamp.get("sec"), int) and isinstance(stamp.get("nsec"), int):
        check(
            stamp["sec"] * 1_000_000_000 + stamp["nsec"] == log_time,
            f"{where}: timestamp {stamp} is not the log time {log_time} ns",
        )


def check_robot(message, topic, where):
    if topic == "/robot/fix":
        lat, lon = message.get("latitude"), message.get("longitude")
        check(
            isinstance(lat, (int, float)) and -90 <= lat <= 90
            and isinstance(lon, (int, float)) and -180 <= lon <= 180,
            f"{where}: latitude {lat!r}, longitude {lon!r} out of range",
        )
    else:
        q = message.get("pose", {}).get("orientation", {})
        parts = [q.get(k) for k in "xyzw"]
        if all(isinstance(c, (int, float)) for c in parts):
            norm = math.sqrt(sum(c * c for c in parts))
            check(abs(norm - 1) < 1e-9, f"{where}: the orientation's norm is {norm}")


def check_recording(path, samples, placed):
    """Checks one recording; returns (geographic, messages) or None."""
    name = f"{path}"
    try:
        f = open(path, "rb")
    except OSError as e:
        check(False, f"{name}: cannot read: {e}")
        return None
    with f:
        try:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        except Exception as e:  # the reader's errors have no common base
            check(False, f"{name}: not a readable MCAP: {e}")
            return None
        if not check(summary is not None and summary.statistics is not None, f"{name}: no summary statistics"):
            return None
        origin = "origin_longitude" in metadata.get(METADATA, {})
        geographic = origin if placed is None else placed
        check(
            METADATA in metadata and "frame_id" in metadata[METADATA],
            f"{name}: no `{METADATA}` metadata record with a frame_id",
        )
        check(origin == geographic, f"{name}: the metadata {'names' if origin else 'names no'} origin")

        expected = dict(STATIC)
        if samples is not None:
            expected.update(ROBOT)
        if not geographic:
            expected = {t: s for t, s in expected.items() if t not in GEOGRAPHIC}
        channels = {c.id: c for c in summary.channels.values()}
        topics = sorted(c.topic for c in channels.values())
        check(topics == sorted(expected), f"{name}: channels {topics}, expected {sorted(expected)}")
        schemas = {}
        for channel in channels.values():
            where = f"{name} {channel.topic}"
            check(channel.message_encoding == "json", f"{where}: message encoding {channel.message_encoding!r}")
            schema = summary.schemas.get(channel.schema_id)
            if not check(schema is not None, f"{where}: no schema"):
                continue
            check(schema.name == expected.get(channel.topic), f"{where}: schema {schema.name!r}")
            check(schema.encoding == "jsonschema", f"{where}: schema encoding {schema.encoding!r}")
            try:
                text = parse_json(schema.data)
            except ValueError as e:
                check(False, f"{where}: the schema is not JSON: {e}")
                continue
            if check(isinstance(text, dict) and text.get("title") == schema.name,
                     f"{where}: the schema's title is not {schema.name}"):
                schemas[channel.id] = text

        want = {t: (1 if t in STATIC else samples) for t in expected}
        counted = {channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items() if i in channels}
        for topic, n in want.items():
            check(counted.get(topic, 0) == n, f"{name} {topic}: {counted.get(topic, 0)} message(s) in the statistics, expected {n}")

        read = {}
        last = 0
        try:
            for _, channel, message in reader.iter_messages(log_time_order=False):
                topic = channel.topic
                i = read.get(topic, 0)
                read[topic] = i + 1
                where = f"{name} {topic} message {i}"
                check(message.log_time >= last, f"{where}: logged at {message.log_time} ns, before {last} ns")
                last = max(last, message.log_time)
                check(message.publish_time == message.log_time, f"{where}: published at {message.publish_time} ns")
                try:
                    value = parse_json(message.data)
                except ValueError as e:
                    check(False, f"{where}: not JSON: {e}")
                    continue
                if not check(isinstance(value, dict), f"{where}: not a JSON object"):
                    continue
                if channel.id in schemas:
                    conforms(value, schemas[channel.id], where)
                if topic in STATIC:
                    check(message.log_time == 0, f"{where}: a static message logged at {message.log_time} ns")
                if topic in ("/boundary", "/waypoints"):
                    check_geojson(value, topic, where)
                if topic in ROBOT:
                    check_robot(value, topic, where)
                check_timestamp(value, message.log_time, where)
                entities = value.get("entities") if topic == "/scene" else None
                if isinstance(entities, list):
                    for entity in entities:
                        check_timestamp(entity, message.log_time, f"{where} entity")
        except Exception as e:  # a broken chunk, a bad CRC
            check(False, f"{name}: reading the messages failed: {e}")
            return None
        for topic, n in want.items():
            check(read.get(topic, 0) == n, f"{name} {topic}: {read.get(topic, 0)} message(s) read, expected {n}")
        check(
            sum(read.values()) == summary.statistics.message_count,
            f"{name}: {sum(read.values())} message(s) read, {summary.statistics.message_count} in the statistics",
        )
        return geographic, sum(read.values())


def main(argv):
    recordings, placed = parse_args(argv)
    plans = runs = messages = placed_count = 0
    for path, samples in recordings:
        result = check_recording(path, samples, placed)
        if result is None:
            continue
        geographic, n = result
        messages += n
        placed_count += geographic
        if samples is None:
            plans += 1
        else:
            runs += 1
    if report("check_mcap"):
        return 1
    print(
        f"check_mcap: valid: {plans} plan(s) and {runs} simulation(s), {placed_count} of them geographic, "
        f"{messages} message(s) in their schemas"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
