"""Checks VDA 5050 2.1.0 order messages the service exports: each against
the vendored order.schema, and the rules of VDA 5050 §6.6.1 (Concept and
logic) and §6.6.2 (Orders and order update) the schema cannot express.

Usage: check_vda5050.py [--schema FILE] [--order FILE]... [--updates FILE]...

--order FILE: one order message (a JSON object), as `Accept:
application/vnd.vda5050.order+json` returns it.
--updates FILE: a stream of order updates, one JSON object a line, as
`application/vnd.vda5050.order+x-ndjson` returns it.
--schema FILE: the order schema; default vendor/vda5050-2.1.0/order.schema
of the repository this script is in.

Every message: valid against the schema (Draft 2020-12, `date-time`
checked), a UTC timestamp, no NaN or infinity, no repeated member, at least
one node and one edge fewer, sequenceIds 2k for node k and 2k + 1 for the
edge leaving it counted from the message's first node, each edge joining
the nodes beside it, the released nodes a prefix (the base) and an edge
released exactly when its end node is, theta in (-pi, pi].

Every stream: one orderId, manufacturer, serialNumber and version;
orderUpdateId 0, 1, 2, ... and headerId up by one a message; the first
update starting at sequenceId 0; every later one starting with the previous
update's decision point (its last released node), resent unchanged; a node
shown in a horizon keeping its nodeId and position when released (the
service never revises a horizon); every node released once, the stitching
node apart, so that the released nodes run 0, 2, 4, ... without a gap.

Exits 1 listing every problem, 2 on a usage error; on success prints one
line.
"""

import json
import math
import re
import sys
from datetime import datetime
from pathlib import Path

import jsonschema

import findings
from findings import check, problems, report

SCHEMA = Path(__file__).resolve().parents[2] / "vendor" / "vda5050-2.1.0" / "order.schema"
VERSION = "2.1.0"


def usage(message):
    findings.usage("check_vda5050", __doc__, message)


def parse_args(argv):
    orders, updates, schema = [], [], SCHEMA
    it = iter(argv)
    for arg in it:
        if arg in ("--order", "--updates", "--schema"):
            value = next(it, None)
            if value is None:
                usage(f"{arg} needs a file")
            if arg == "--order":
                orders.append(value)
            elif arg == "--updates":
                updates.append(value)
            else:
                schema = Path(value)
        elif arg in ("-h", "--help"):
            print(__doc__)
            sys.exit(0)
        else:
            usage(f"unexpected argument {arg!r}")
    if not orders and not updates:
        usage("give at least one --order or --updates file")
    return orders, updates, schema


RFC3339 = re.compile(
    r"^(\d{4}-\d{2}-\d{2})[Tt](\d{2}:\d{2}:\d{2})(\.\d+)?([Zz]|[+-]\d{2}:\d{2})$"
)


def rfc3339(value):
    """RFC 3339 date-time, for when jsonschema has no checker of its own
    (it needs the optional rfc3339-validator package)."""
    if not isinstance(value, str):
        return True
    m = RFC3339.match(value)
    if not m:
        return False
    zone = "+00:00" if m[4] in "Zz" else m[4]
    datetime.fromisoformat(f"{m[1]}T{m[2]}{zone}")
    return True


def validator(path):
    try:
        schema = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        print(f"check_vda5050: cannot read the schema {path}: {e}", file=sys.stderr)
        sys.exit(1)
    cls = jsonschema.Draft202012Validator
    cls.check_schema(schema)
    checker = jsonschema.FormatChecker()
    if "date-time" not in checker.checkers:
        checker.checks("date-time", raises=ValueError)(rfc3339)
    return cls(schema, format_checker=checker)


def no_constant(name):
    raise ValueError(f"{name} is not a JSON number (VDA 5050 §6.1.4)")


def unique_members(pairs):
    obj = {}
    for key, value in pairs:
        if key in obj:
            raise ValueError(f"member {key!r} appears twice")
        obj[key] = value
    return obj


def parse(text):
    return json.loads(text, parse_constant=no_constant, object_pairs_hook=unique_members)


def check_message(where, message, schema):
    """The rules one message keeps by itself; False if it is too broken for
    the stream checks."""
    errors = sorted(schema.iter_errors(message), key=lambda e: list(e.absolute_path))
    for e in errors:
        pointer = "/" + "/".join(str(p) for p in e.absolute_path)
        problems.append(f"{where}: schema: at {pointer}: {e.message}")
    if errors:
        return False
    check(message["version"] == VERSION, f"{where}: version {message['version']!r}, expected {VERSION!r}")
    check(message["timestamp"][-1:] in ("Z", "z"), f"{where}: timestamp {message['timestamp']!r} is not in UTC")
    nodes, edges = message["nodes"], message["edges"]
    if not check(nodes, f"{where}: an order has at least one node"):
        return False
    ok = check(len(edges) == len(nodes) - 1, f"{where}: {len(nodes)} nodes need {len(nodes) - 1} edges, found {len(edges)}")
    first = nodes[0]["sequenceId"]
    ok &= check(first % 2 == 0, f"{where}: node 0 has the odd sequenceId {first}")
    for k, node in enumerate(nodes):
        ok &= check(node["sequenceId"] == first + 2 * k,
                    f"{where}: node {k} ({node['nodeId']}) has sequenceId {node['sequenceId']}, expected {first + 2 * k}")
        theta = node.get("nodePosition", {}).get("theta")
        if theta is not None:
            check(-math.pi < theta <= math.pi, f"{where}: node {k} ({node['nodeId']}) has theta {theta} outside (-pi, pi]")
    base = next((k for k, n in enumerate(nodes) if not n["released"]), len(nodes))
    ok &= check(base > 0, f"{where}: the first node is not released")
    for k in range(base, len(nodes)):
        ok &= check(not nodes[k]["released"], f"{where}: node {k} ({nodes[k]['nodeId']}) is released after the horizon began")
    for k, edge in enumerate(edges[: len(nodes) - 1]):
        start, end = nodes[k], nodes[k + 1]
        e = f"{where}: edge {k} ({edge['edgeId']})"
        ok &= check(edge["sequenceId"] == start["sequenceId"] + 1,
                    f"{e} has sequenceId {edge['sequenceId']}, expected {start['sequenceId'] + 1}")
        ok &= check(edge["startNodeId"] == start["nodeId"], f"{e} starts at {edge['startNodeId']}, not at node {k} ({start['nodeId']})")
        ok &= check(edge["endNodeId"] == end["nodeId"], f"{e} ends at {edge['endNodeId']}, not at node {k + 1} ({end['nodeId']})")
        ok &= check(edge["released"] == end["released"],
                    f"{e} is {'' if edge['released'] else 'un'}released between a "
                    f"{'released' if start['released'] else 'horizon'} node and a {'released' if end['released'] else 'horizon'} one")
    return ok


def read_json(path):
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        problems.append(f"{path}: cannot read: {e}")
        return None


def check_order(path, schema):
    text = read_json(path)
    if text is None:
        return 0
    try:
        message = parse(text)
    except ValueError as e:
        problems.append(f"{path}: not JSON: {e}")
        return 0
    if not check_message(path, message, schema):
        return 0
    if message["orderUpdateId"] == 0:
        check(message["nodes"][0]["sequenceId"] == 0,
              f"{path}: the first message of an order starts at sequenceId {message['nodes'][0]['sequenceId']}, not 0")
    return len(message["nodes"])


def check_updates(path, schema):
    """Returns (updates, released nodes)."""
    text = read_json(path)
    if text is None:
        return 0, 0
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    if not check(lines, f"{path}: no updates"):
        return 0, 0
    previous = None
    released = 0
    seen = set()  # nodeIds released so far
    horizon = {}  # sequenceId -> node, as last shown unreleased
    for n, line in enumerate(lines, start=1):
        where = f"{path}:{n}"
        try:
            message = parse(line)
        except ValueError as e:
            problems.append(f"{where}: not one JSON object: {e}")
            return n - 1, released
        if not check_message(where, message, schema):
            return n - 1, released
        nodes = message["nodes"]
        if previous is None:
            check(message["orderUpdateId"] == 0, f"{where}: the first update has orderUpdateId {message['orderUpdateId']}, not 0")
            check(nodes[0]["sequenceId"] == 0, f"{where}: the first update starts at sequenceId {nodes[0]['sequenceId']}, not 0")
            fresh = nodes
        else:
            for member in ("orderId", "manufacturer", "serialNumber", "version"):
                check(message[member] == previous[member],
                      f"{where}: {member} {message[member]!r} differs from the previous update's {previous[member]!r}")
            check(message["orderUpdateId"] == previous["orderUpdateId"] + 1,
                  f"{where}: orderUpdateId {message['orderUpdateId']} does not follow {previous['orderUpdateId']}")
            check(message["headerId"] == previous["headerId"] + 1,
                  f"{where}: headerId {message['headerId']} does not follow {previous['headerId']}")
            decision = [node for node in previous["nodes"] if node["released"]][-1]
            stitch = nodes[0]
            if not check(stitch == decision,
                         f"{where}: the first node ({stitch['nodeId']}, sequenceId {stitch['sequenceId']}) is not the previous "
                         f"update's decision point ({decision['nodeId']}, sequenceId {decision['sequenceId']}) unchanged"):
                return n, released
            fresh = nodes[1:]
        for node in fresh:
            seq, node_id = node["sequenceId"], node["nodeId"]
            shown = horizon.pop(seq, None)
            if shown is not None:
                check(shown["nodeId"] == node_id and shown.get("nodePosition") == node.get("nodePosition"),
                      f"{where}: sequenceId {seq} was {shown['nodeId']} at {shown.get('nodePosition')} in the horizon, "
                      f"and is now {node_id} at {node.get('nodePosition')}")
            if node["released"]:
                check(node_id not in seen, f"{where}: {node_id} (sequenceId {seq}) is released a second time")
                seen.add(node_id)
                released += 1
            else:
                horizon[seq] = node
        previous = message
    return len(lines), released


def main(argv):
    orders, streams, schema_path = parse_args(argv)
    schema = validator(schema_path)
    nodes = sum(check_order(path, schema) for path in orders)
    updates = released = 0
    for path in streams:
        u, r = check_updates(path, schema)
        updates += u
        released += r
    if report("check_vda5050"):
        return 1
    print(
        f"check_vda5050: VDA 5050 {VERSION} valid: {len(orders)} order(s) with {nodes} node(s), "
        f"{len(streams)} update stream(s) with {updates} update(s) releasing {released} node(s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
