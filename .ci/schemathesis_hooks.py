"""Schemathesis hooks for .ci/schemathesis: what the fuzzer needs to know about
patrol that its OpenAPI document cannot say.

1. Endless streams. `POST /v1/plans/stream` and `POST /v1/fleet/plans/stream`
   without `count` or `laps` never end, and the fuzzer reads each response to
   its end: every stream request that gives neither is given a `count`.
2. NDJSON. The fuzzer validates JSON bodies only; `ndjson_lines_conformance`
   validates each line of an `application/x-ndjson` body against the schema
   the document gives for one line.
3. Refusals no JSON Schema can state. The document states every member's
   type, range, size and the members that exclude or need one another, so a
   request it allows is refused only for a reason that depends on several
   values at once (a seed outside the trapping region, an orbit that escapes
   or is not chaotic, a spacing that does not suit the contour's length, a
   product of members over a limit of the service, a robot that stalls).
   Each such reason is listed in SEMANTIC below by the member it is reported
   at and the words of its message; a 422 to a schema-valid request is kept
   as a failure unless every error in it is one of these.
"""

import json
import re

import jsonschema_rs
import schemathesis

STREAM_COUNT = 64

# (pointer, message) patterns of refusals that depend on several members or on
# the run itself. A pattern matches the whole pointer and the start of the
# message.
SEMANTIC = [
    # The seed must lie in the trapping region Ω of the classical map; an
    # orbit of any other map must stay bounded and be chaotic.
    (r"/chaos/seed", r"seed \(.*\) lies outside the trapping region"),
    (r"/chaos", r"the orbit from this seed "),
    (r"/(chaos|seed)", r"the orbit escaped to infinity"),
    # A key is at most 1024 bytes of UTF-8 (the schema can count characters
    # only); a named secret must be one the service holds.
    (r"/chaos/seed/key", r"seed key must be 1 to \d+ bytes long"),
    (r"/chaos/seed/secret", r"this chaos secret looks typed, not random"),
    (r"/chaos/seed/secret_ref", r"(this service holds no named chaos secrets|no chaos secret of this name)"),
    # A contour's length against its samples.
    (r"/contour/(vertices|geojson(/\w+)*)", r"vertices all coincide"),
    (r"/contour/points/\d+", r"points\[\d+\] and points\[\d+\] coincide"),
    (r"/spacing", r"spacing = \S+ m gives \S+ samples per lap"),
    (r"/laps", r"laps(( × samples)? = \d+ is out of range: expected 1 to \d+ (waypoints|laps of))"),
    (r"/surveillance/spacing", r"spacing = \S+ is not allowed: expected a number of metres giving"),
    # Sums and products of members against the service's limits.
    (r"/count", r"the plan would pass the largest index"),
    (r"/start_index", r"start_index = \d+ is beyond the \d+ reachable here"),
    (r"/(iterations|transient)", r"transient \+ iterations = \d+ is more than"),
    (r"/(points|columns)", r"columns × points = \d+ is more than"),
    (r"/(transient|columns)", r"columns × \(transient \+ points\) = \d+ iterations is more than"),
    (r"/observer", r"this grid may cost up to"),
    # Members ordered against one another.
    (r"/diameter_max", r"diameter_max = \S+ must be (more than|at least) diameter_min"),
    (r"/a_max", r"a_max = "),
    (r"/robot/dt", r"dt = \S+ is not allowed: expected at most 0.5 / max\(k1, k2\)"),
    (r"/robot/(stall_timeout|output_interval)", r"\w+ = \S+ is not allowed: expected a number of seconds in \[dt\b"),
    # Fleets: ids distinct and counted in bytes, offsets within the
    # contour's perimeter, robots × waypoints within max_count, and each
    # robot's derived seed validated as any seed.
    (r"/robots/\d+/id", r"(robot id .* is already robot \d+'s|a robot id is 1 to \d+ bytes)"),
    (r"/robots/\d+/id", r"this robot's seed, derived from the fleet's"),
    (r"/robots/\d+/offset", r"offset = \S+ is outside \[0, L\)"),
    (r"/(count|laps)", r"\d+ robots of \d+ waypoints are \d+ waypoints"),
    # Fleet simulations: robots that start closer than the separation they
    # are to keep, and a robot's run named by its id.
    (r"/min_separation", r"robots \".*\" and \".*\" start \S+ m apart, closer than min_separation"),
    (r"/robot", r"robot \".*\": the robot did not reach waypoint"),
    # Drop-outs name the fleet's robots, each once, and leave one on duty.
    (r"/dropouts/\d+/id", r"(the fleet has no robot \".*\"|robot \".*\" already drops out)"),
    (r"/dropouts", r"all \d+ robots drop out"),
    # A fleet's one-robot exports name their robot among the fleet's.
    (r"/export/robot", r"(the fleet has no robot \".*\"|\S+ holds one robot's route)"),
    # Detection estimates: each trial's generator validated as any seed, and
    # trials × boundary points within a bound.
    (r"/trials", r"trials × (boundary points|robots|the robots' start indices) = \d+ × \d+"),
    (r"/chaos", r"trial \d+'s generator"),
    (r"/robots/\d+/id", r"this robot's seed in a trial"),
    # A resumed state must be on a bounded orbit of the map.
    (r"/resume/state", r"state \(.*\) is not on a bounded orbit"),
    # A cursor's content is the service's own sealed text.
    (r"/cursor", r""),
    # Geographic contours: what a position's ranges cannot tell, the reach
    # of the whole ring about its origin, its shape, and names counted in
    # bytes or dates checked against the calendar.
    (r"/origin|/contour(/[\w]+)*", r"(the origin is|this point is) \S+ km from"),
    (r"/origin|/contour", r"the contour(, in metres about the origin,)? and its vicinity (reach|come within)"),
    (r"/origin|/contour(/[\w]+)*", r"the contour or its vicinity crosses the antimeridian"),
    (r"/contour(/[\w]+)*", r"the ring crosses itself"),
    (r"/contour/geojson(/[\w]+)*", r"the ring does not close"),
    (r"/export/\w+", r"\w+ must be 1 to \d+ bytes of text"),
    (r"/export/timestamp", r"expected an ISO 8601 time in UTC"),
    # What only running the plan or the robot tells.
    (r"/robot", r"(at d = \S+ m: )?the robot did not reach waypoint"),
    (r"/end(/\w+)?", r".*max_steps"),
    (r"/end(/\w+)?", r".*(max_samples_out|max_count)"),
    (r"/steps", r"the runs need more than the service's max_steps"),
    (r"/target_lap_time", r"lap_time = \S+ s is not reachable"),
    (r"/tolerance", r"no diameter met lap_time within the tolerance"),
    (r"/contour", r"the fixed-frame exponent cannot be estimated"),
]


def _semantic(error):
    pointer = error.get("pointer", "")
    detail = error.get("detail", "")
    return any(
        re.fullmatch(p, pointer) and re.match(d, detail) for p, d in SEMANTIC
    )


@schemathesis.hook
def map_case(ctx, case):
    body = case.body
    if (
        case.operation.path in ("/v1/plans/stream", "/v1/fleet/plans/stream")
        and isinstance(body, dict)
        and body.get("count") is None
        and body.get("laps") is None
    ):
        case.body = {**body, "count": STREAM_COUNT}
    return case


@schemathesis.hook
def filter_failure(ctx, failure, case, response):
    if getattr(failure, "code", None) != "ST202" or response.status_code != 422:
        return True
    try:
        errors = json.loads(response.content)["errors"]
    except (ValueError, KeyError, TypeError):
        return True
    return not (errors and all(_semantic(e) for e in errors))


_line_validators = {}


def _line_validator(case):
    operation = case.operation
    key = (operation.method, operation.path)
    if key not in _line_validators:
        raw = operation.schema.raw_schema
        content = raw["paths"][operation.path][operation.method.lower()]["responses"]["200"]["content"]
        line = dict(content["application/x-ndjson"]["schema"])
        line["components"] = raw["components"]
        _line_validators[key] = jsonschema_rs.Draft202012Validator(line)
    return _line_validators[key]


@schemathesis.check
def ndjson_lines_conformance(ctx, response, case):
    """Each line of a 200 NDJSON body is a JSON value its schema allows."""
    content_type = response.headers.get("content-type", [""])[0]
    if response.status_code != 200 or not content_type.startswith("application/x-ndjson"):
        return None
    validator = _line_validator(case)
    for number, line in enumerate(response.content.splitlines(), start=1):
        try:
            value = json.loads(line)
        except ValueError as e:
            raise AssertionError(f"line {number} is not JSON: {e}") from None
        errors = [e.message for e in validator.iter_errors(value)]
        if errors:
            raise AssertionError(f"line {number} violates its schema: {errors[0]}\n{line[:500]!r}")
    return None
