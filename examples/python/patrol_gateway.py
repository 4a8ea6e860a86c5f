#!/usr/bin/env python3
"""A robot gateway driving one `Patrol` session of patrol.v1.PatrolPlanner.

The gateway generates its Python stubs from proto/patrol/v1/patrol.proto at
run time (into a temporary directory, with grpc_tools.protoc), then:

1. runs a reference session without interruption, and checks that the
   unary `Plan` call gives the same waypoints;
2. starts a session for the robot, reads its batches and reports progress as
   a simulated robot reaches waypoints, keeping the last sealed cursor;
3. drops the stream midway (the call is cancelled, as when a robot's link
   goes down) and closes the connection;
4. resumes from the last cursor on a new connection (to `--resume-target`,
   another replica holding the same cursor keys, when given) and finishes
   the session;
5. checks that the indices run 0, 1, ..., count - 1 with nothing lost or
   repeated, that every waypoint is the reference's bit for bit, and that
   resuming from the final cursor hands out nothing more.

The cursor continues after the last waypoint *received*, not the last one
reached: a gateway keeps the waypoints it has received and the robot has not
reached yet, and hands them to the robot after a reconnection before the new
ones.

Exit status: 0 when every check passed; 1 when the service answered but a
check failed; 2 on a usage error; 3 when the service could not be reached or
a call failed (the message names the call and the gRPC status).

Needs Python 3.11 and grpcio, grpcio-tools and protobuf (requirements.txt
beside this file).
"""

from __future__ import annotations

import argparse
import collections
import importlib
import math
import os
import queue
import struct
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import grpc
from grpc_tools import protoc

# Exit statuses; argparse exits with 2 on a usage error.
EXIT_OK = 0
EXIT_CHECK_FAILED = 1
EXIT_CALL_FAILED = 3

# The proto, relative to its include root.
PROTO_FILE = "patrol/v1/patrol.proto"
# The include root in this repository: <repo>/proto.
DEFAULT_PROTO_ROOT = Path(__file__).resolve().parents[2] / "proto"

# The service's limits (proto comments).
MAX_WINDOW = 65_536
MAX_ROBOT_ID_BYTES = 128

# Where the environment may hold the API key, so that it stays off the
# command line. Not PATROL_*: the service refuses to start when it finds a
# PATROL_* variable it does not know.
API_KEY_ENV = "GATEWAY_API_KEY"

# A waypoint: (index, x, y).
Waypoint = tuple[int, float, float]


class CheckFailed(Exception):
    """The service answered, but not as the contract says."""


class CallFailed(Exception):
    """The service could not be reached, or a call ended with an error."""


def log(message: str, *, error: bool = False) -> None:
    print(message, file=sys.stderr if error else sys.stdout, flush=True)


# --- stubs ------------------------------------------------------------------


def generate_stubs(proto_root: Path, out_dir: Path) -> tuple[Any, Any]:
    """Compiles the proto into `out_dir` and imports the generated modules.

    Returns (patrol_pb2, patrol_pb2_grpc).
    """
    proto = proto_root / PROTO_FILE
    if not proto.is_file():
        raise CallFailed(f"{proto} not found: pass --proto-root (the directory holding {PROTO_FILE})")
    well_known = resources.files("grpc_tools") / "_proto"
    status = protoc.main(
        [
            "grpc_tools.protoc",
            f"--proto_path={proto_root}",
            f"--proto_path={well_known}",
            f"--python_out={out_dir}",
            f"--grpc_python_out={out_dir}",
            str(proto),
        ]
    )
    if status != 0:
        raise CallFailed(f"grpc_tools.protoc failed on {proto} (status {status}; its message is above)")
    # Regular packages, so that no other `patrol` on sys.path can shadow them.
    package = out_dir
    for part in Path(PROTO_FILE).parent.parts:
        package = package / part
        (package / "__init__.py").touch()
    sys.path.insert(0, str(out_dir))
    importlib.invalidate_caches()
    module = PROTO_FILE.removesuffix(".proto").replace("/", ".")
    return importlib.import_module(module + "_pb2"), importlib.import_module(module + "_pb2_grpc")


# --- the robot's side of a session -----------------------------------------


class Outbox:
    """The messages a robot sends on one stream: the request iterator gRPC
    consumes, on its own thread, until `close`."""

    _CLOSE = object()

    def __init__(self, first: Any) -> None:
        self._queue: queue.Queue[Any] = queue.Queue()
        self._queue.put(first)

    def send(self, message: Any) -> None:
        self._queue.put(message)

    def close(self) -> None:
        self._queue.put(self._CLOSE)

    def __iter__(self) -> Iterator[Any]:
        while (message := self._queue.get()) is not self._CLOSE:
            yield message


@dataclass
class Robot:
    """A simulated robot: the waypoints it has received and not reached yet,
    in order. It reaches `stride` of them per move; the gateway holds them
    across reconnections."""

    stride: int
    pending: collections.deque[Waypoint] = field(default_factory=collections.deque)
    reached: int = 0
    heading: float = 0.0
    _last: Waypoint | None = None

    def move(self) -> Waypoint:
        """Reaches the next waypoints; returns the last one reached."""
        for _ in range(min(self.stride, len(self.pending))):
            waypoint = self.pending.popleft()
            if self._last is not None:
                self.heading = math.atan2(waypoint[2] - self._last[2], waypoint[1] - self._last[1])
            self._last = waypoint
            self.reached += 1
        assert self._last is not None
        return self._last


@dataclass
class Session:
    """What one stream of a session handed out."""

    waypoints: list[Waypoint]
    batches: int
    cursor: str
    interrupted: bool


def bits(value: float) -> bytes:
    """The IEEE 754 binary64 encoding of `value`: equal bits, not merely
    equal values (-0.0 differs from 0.0)."""
    return struct.pack("<d", value)


@dataclass(frozen=True)
class Settings:
    """What every stream of the gateway shares."""

    pb: Any
    total: int
    window: int
    timeout: float
    metadata: tuple[tuple[str, str], ...] | None
    verbose: bool


def read_batch(response: Any, next_index: int, acknowledged: int, settings: Settings) -> list[Waypoint]:
    """The waypoints of one response, checked against the contract: they
    continue at `next_index`, carry a cursor, and keep within the session's
    length and the window."""
    batch = response.batch
    n = len(batch.x)
    if batch.first_index != next_index:
        raise CheckFailed(f"a batch starts at index {batch.first_index}, expected {next_index}")
    if n == 0 or len(batch.y) != n:
        raise CheckFailed(f"a batch at {next_index} has {n} abscissae and {len(batch.y)} ordinates")
    if not response.cursor:
        raise CheckFailed(f"the batch at {next_index} carries no cursor")
    end = next_index + n
    if end > settings.total:
        raise CheckFailed(f"the service handed out waypoint {end - 1} of a {settings.total}-waypoint session")
    if end - acknowledged > settings.window:
        raise CheckFailed(f"{end - acknowledged} waypoints unacknowledged ahead of the robot, window {settings.window}")
    waypoints = [(next_index + k, batch.x[k], batch.y[k]) for k in range(n)]
    if settings.verbose:
        log(f"    batch {next_index}..{end - 1} ({n}), cursor {len(response.cursor)} chars")
    return waypoints


def run_session(
    settings: Settings, stub: Any, first: Any, robot: Robot, next_index: int, *, interrupt_at: int | None = None
) -> Session:
    """Runs one `Patrol` stream from its first message (`start` or `resume`).

    `next_index` is the index the stream's first batch must start at. The
    robot moves only while the service owes it nothing (its window is full,
    or every waypoint is out), and reports the progress that frees room in
    the window; the service then sends the next batch. With `interrupt_at`,
    the call is cancelled once that many waypoints have been received in all.
    """
    pb, total = settings.pb, settings.total
    outbox = Outbox(first)
    call = stub.Patrol(iter(outbox), timeout=settings.timeout, metadata=settings.metadata)
    # The service counts the window from where this stream started.
    acknowledged = next_index
    received: list[Waypoint] = []
    cursor = ""
    batches = 0
    try:
        while True:
            if min(settings.window - (next_index - acknowledged), total - next_index) > 0:
                response = next(call, None)
                if response is None:
                    raise CheckFailed(f"the stream ended at waypoint {next_index} of {total}")
                waypoints = read_batch(response, next_index, acknowledged, settings)
                next_index += len(waypoints)
                batches += 1
                received.extend(waypoints)
                robot.pending.extend(waypoints)
                cursor = response.cursor
                if interrupt_at is not None and next_index >= interrupt_at:
                    call.cancel()
                    return Session(received, batches, cursor, interrupted=True)
            elif robot.pending:
                index, x, y = robot.move()
                # Report only what frees room in this stream's window: a
                # waypoint sent before a reconnection counts for nothing here.
                if index >= acknowledged and next_index < total:
                    pose = pb.Pose(x=x, y=y, theta=robot.heading)
                    outbox.send(pb.PatrolRequest(progress=pb.PatrolProgress(reached_index=index, pose=pose)))
                    acknowledged = index + 1
            else:
                break
        # Every waypoint is out: the service ends the stream (status OK).
        if (extra := next(call, None)) is not None:
            raise CheckFailed(f"a message after the session's last waypoint (batch at {extra.batch.first_index})")
        return Session(received, batches, cursor, interrupted=False)
    finally:
        outbox.close()


# --- the gateway ------------------------------------------------------------


def plan_request(pb: Any, count: int) -> Any:
    """A circle of radius 5 m sampled 40 times, waypoints fitted into a 1.6 m
    vicinity, the paper's Hénon map from its default seed."""
    return pb.PlanRequest(
        contour=pb.Contour(circle=pb.Circle(radius=5.0)),
        samples=40,
        vicinity=pb.Vicinity(diameter=1.6, adaptation=pb.ADAPTATION_FIT),
        count=count,
    )


def open_channel(target: str, timeout: float) -> grpc.Channel:
    channel = grpc.insecure_channel(target)
    try:
        grpc.channel_ready_future(channel).result(timeout=timeout)
    except grpc.FutureTimeoutError:
        channel.close()
        raise CallFailed(f"cannot reach the service at {target} within {timeout:g} s") from None
    return channel


def compare(what: str, got: list[Waypoint], reference: list[Waypoint]) -> None:
    if len(got) != len(reference):
        raise CheckFailed(f"{what}: {len(got)} waypoints, the reference has {len(reference)}")
    for (i, x, y), (ri, rx, ry) in zip(got, reference, strict=True):
        if i != ri or bits(x) != bits(rx) or bits(y) != bits(ry):
            raise CheckFailed(f"{what}: waypoint {i} is ({x!r}, {y!r}), the reference's {ri} is ({rx!r}, {ry!r})")


def check_contiguous(waypoints: list[Waypoint], count: int) -> None:
    for position, (index, _, _) in enumerate(waypoints):
        if index != position:
            kind = "repeated" if index < position else "skipped"
            raise CheckFailed(f"waypoint {position} has index {index}: waypoints were {kind}")
    if len(waypoints) != count:
        raise CheckFailed(f"{len(waypoints)} waypoints received, the plan has {count}")


@dataclass
class Progress:
    """Which step the gateway is at, for the failure message."""

    step: str = "generating the stubs"


def run(args: argparse.Namespace, pb: Any, pb_grpc: Any, progress: Progress) -> None:
    metadata = (("authorization", f"Bearer {args.api_key}"),) if args.api_key else None
    settings = Settings(pb, args.count, args.window, args.timeout, metadata, args.verbose)
    stride = max(1, args.window // 3)
    resume_target = args.resume_target or args.target

    def start() -> Any:
        plan = plan_request(pb, args.count)
        return pb.PatrolRequest(start=pb.PatrolStart(robot_id=args.robot_id, plan=plan, window=args.window))

    def resume(cursor: str) -> Any:
        return pb.PatrolRequest(resume=pb.PatrolResume(robot_id=args.robot_id, cursor=cursor, window=args.window))

    progress.step = f"connecting to {args.target}"
    with open_channel(args.target, args.timeout) as channel:
        stub = pb_grpc.PatrolPlannerStub(channel)

        progress.step = "the reference session"
        reference = run_session(settings, stub, start(), Robot(stride), 0)
        check_contiguous(reference.waypoints, args.count)
        log(f"reference: {len(reference.waypoints)} waypoints in {reference.batches} batches, uninterrupted")

        progress.step = "Plan"
        plan = stub.Plan(plan_request(pb, args.count), timeout=args.timeout, metadata=metadata)
        compare("Plan", [(w.index, w.x, w.y) for w in plan.waypoints], reference.waypoints)
        log(f"Plan: the same {len(plan.waypoints)} waypoints, bit for bit")

        progress.step = "the session (start)"
        robot = Robot(stride)
        first = run_session(settings, stub, start(), robot, 0, interrupt_at=args.interrupt_at)
        if not first.interrupted:
            raise CheckFailed(f"the session ended before waypoint {args.interrupt_at}")
    log(
        f"session: {len(first.waypoints)} waypoints in {first.batches} batches, then the stream dropped "
        f"(robot at {robot.reached}, {len(robot.pending)} received and not reached; "
        f"cursor of {len(first.cursor)} chars)"
    )
    if len(first.waypoints) == args.count:
        log("  (every waypoint had been received already: a smaller --window drops the stream midway)")

    progress.step = f"connecting to {resume_target}"
    with open_channel(resume_target, args.timeout) as channel:
        stub = pb_grpc.PatrolPlannerStub(channel)

        progress.step = "the session (resume)"
        carried = len(robot.pending)
        second = run_session(settings, stub, resume(first.cursor), robot, len(first.waypoints))
        where = "another replica" if resume_target != args.target else "a new connection"
        log(
            f"resumed on {where} ({resume_target}) at waypoint {len(first.waypoints)}: "
            f"{len(second.waypoints)} waypoints in {second.batches} batches; the robot reached "
            f"its {carried} carried-over waypoints first"
        )
        waypoints = first.waypoints + second.waypoints
        check_contiguous(waypoints, args.count)
        compare("the resumed session", waypoints, reference.waypoints)
        if robot.reached != args.count or robot.pending:
            raise CheckFailed(f"the robot reached {robot.reached} of {args.count} waypoints")

        progress.step = "resuming from the final cursor"
        # A stream that handed out nothing leaves the cursor it resumed from.
        final_cursor = second.cursor or first.cursor
        after = run_session(settings, stub, resume(final_cursor), Robot(stride), args.count)
        if after.waypoints:
            raise CheckFailed(f"resuming from the final cursor handed out {len(after.waypoints)} more waypoints")
    log(
        f"checked: indices 0..{args.count - 1} contiguous, nothing lost or repeated, x and y identical "
        "to the reference bit for bit; the final cursor resumes into an empty session"
    )


def describe(error: grpc.RpcError, api_key: str | None) -> str:
    code = error.code()
    message = f"{code.name}: {error.details()}"
    if code is grpc.StatusCode.UNAUTHENTICATED:
        if api_key:
            message += " (the service refused the API key given)"
        else:
            message += f" (the service wants an API key: pass --api-key KEY or set {API_KEY_ENV})"
    elif code is grpc.StatusCode.DEADLINE_EXCEEDED:
        message += " (raise --timeout, or check that the service is not overloaded)"
    elif code is grpc.StatusCode.UNAVAILABLE:
        message += " (the service is down, shutting down, or not at that address)"
    return message


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="Drive a Patrol session, drop it midway, resume it from its sealed cursor, and check "
        "that it continues bit for bit.",
        epilog="Exit status: 0 all checks passed, 1 a check failed, 2 usage error, 3 the service could not "
        "be reached or a call failed.",
    )
    parser.add_argument("--target", default="127.0.0.1:50051", help="the gRPC address, host:port (default %(default)s)")
    parser.add_argument(
        "--resume-target",
        metavar="HOST:PORT",
        help="resume on this replica (one holding the same cursor keys); default: --target",
    )
    parser.add_argument(
        "--api-key",
        default=os.environ.get(API_KEY_ENV) or None,
        help=f"sent as `authorization: Bearer KEY` metadata (default: ${API_KEY_ENV}, if set)",
    )
    parser.add_argument(
        "--robot-id", default="gateway-robot-1", help="the robot's id, 1 to 128 bytes (default %(default)s)"
    )
    parser.add_argument(
        "--count",
        type=int,
        default=200,
        help="waypoints in the session, at most the service's max_count (default %(default)s)",
    )
    parser.add_argument(
        "--window", type=int, default=16, help="most waypoints unacknowledged, 1 to 65536 (default %(default)s)"
    )
    parser.add_argument(
        "--interrupt-at",
        type=int,
        metavar="N",
        help="drop the stream once N waypoints have been received (default: count / 2)",
    )
    parser.add_argument(
        "--timeout", type=float, default=10.0, help="deadline of every call, seconds (default %(default)s)"
    )
    parser.add_argument("--proto-root", type=Path, default=DEFAULT_PROTO_ROOT, help="directory holding " + PROTO_FILE)
    parser.add_argument("-v", "--verbose", action="store_true", help="log every batch")
    args = parser.parse_args(argv)
    if args.count < 2:
        parser.error("--count must be at least 2")
    if not 1 <= args.window <= MAX_WINDOW:
        parser.error(f"--window must be 1 to {MAX_WINDOW}")
    if not 1 <= len(args.robot_id.encode()) <= MAX_ROBOT_ID_BYTES:
        parser.error(f"--robot-id must be 1 to {MAX_ROBOT_ID_BYTES} bytes")
    if args.interrupt_at is None:
        args.interrupt_at = args.count // 2
    if not 1 <= args.interrupt_at < args.count:
        parser.error("--interrupt-at must be 1 to count - 1")
    if not args.timeout > 0:
        parser.error("--timeout must be positive")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    began = time.monotonic()
    log(
        f"patrol gateway: {args.target}, robot {args.robot_id!r}, {args.count} waypoints, window {args.window}, "
        f"deadline {args.timeout:g} s per call" + (", with an API key" if args.api_key else "")
    )
    progress = Progress()
    try:
        with tempfile.TemporaryDirectory(prefix="patrol-stubs-") as out_dir:
            pb, pb_grpc = generate_stubs(args.proto_root, Path(out_dir))
            run(args, pb, pb_grpc, progress)
    except CheckFailed as e:
        log(f"FAILED during {progress.step}: {e}", error=True)
        return EXIT_CHECK_FAILED
    except CallFailed as e:
        log(f"ERROR during {progress.step}: {e}", error=True)
        return EXIT_CALL_FAILED
    except grpc.RpcError as e:
        log(f"ERROR during {progress.step}: {describe(e, args.api_key)}", error=True)
        return EXIT_CALL_FAILED
    log(f"OK ({time.monotonic() - began:.2f} s)")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
