#!/usr/bin/env python3
"""What the heap holds at its peak, part by part, from a DHAT profile.

Reads the JSON that `valgrind --tool=dhat` writes and sums the bytes live at
the heap's global peak (t-gmax) by part (PARTS below). With `--per N` the
bytes are also divided by N (the number of idle sessions at the peak).

Standard library only. Run by bench/session_parts.sh.

    heap_parts.py PROFILE.json [--per N] [--top K]
"""

import argparse
import json
import re
from collections import defaultdict

# (part, pattern): each allocation site goes to the first part whose pattern
# matches any of its frames, so that the specific parts (a buffer, the
# session's task) come before the layers every allocation passes through.
PARTS = [
    ("tonic: decoding buffer", r"tonic::codec::decode::Streaming<T>::new"),
    ("tonic: encoding buffer", r"new_server<tonic_prost::codec::ProstEncoder|tonic::codec::encode::"),
    ("session: task (its future)", r"new_task<tracing::instrument::Instrumented<patrol::grpc::patrol"),
    ("session: state (OpenSession)", r"new<patrol::service::sessions::OpenSession>"),
    ("session: plan bytes", r"patrol::session::plan_bytes"),
    ("session: outbound channel", r"tokio::sync::mpsc::chan::channel"),
    ("session: placement and inbound boxes", r"new<patrol::grpc::convert::Placement>|new<tokio_stream::stream_ext::map::Map<tonic::codec::decode"),
    ("session: span (tracing)", r"tracing_subscriber::registry|tracing_subscriber::fmt|tracing::span::Span::new"),
    ("h2 stream task (hyper)", r"new_task<hyper::proto::h2::server::H2Stream"),
    ("response body boxes", r"tonic::body::Body::new"),
    ("h2: streams and frames", r"h2::proto::|h2::codec::|h2::frame::"),
    ("hyper: other", r"hyper::"),
    ("tonic: other", r"tonic::"),
    ("tokio: other", r"tokio::"),
    ("call: admission and metrics", r"patrol::grpc::admit::|patrol::service::admission::"),
    ("the service: other", r"patrol::"),
]
PATTERNS = [(part, re.compile(pattern)) for part, pattern in PARTS]

FRAME_NAME = re.compile(r"^0x[0-9A-Fa-f]+: (.*?)(?: \(.*\))?$")


def frame_name(text):
    m = FRAME_NAME.match(text)
    return m.group(1) if m else text


def part_of(frames):
    names = [frame_name(f) for f in frames]
    for part, rx in PATTERNS:
        if any(rx.search(n) for n in names):
            return part
    return "other"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("profile")
    ap.add_argument("--per", type=int, default=0, help="divide by this many sessions")
    ap.add_argument("--top", type=int, default=0, help="also list the K largest sites")
    args = ap.parse_args()
    with open(args.profile) as f:
        dhat = json.load(f)
    ftbl = dhat["ftbl"]
    by_part = defaultdict(lambda: [0, 0])
    sites = []
    for pp in dhat["pps"]:
        live, blocks = pp.get("gb", 0), pp.get("gbk", 0)
        if live == 0:
            continue
        frames = [ftbl[i] for i in pp["fs"]]
        part = part_of(frames)
        by_part[part][0] += live
        by_part[part][1] += blocks
        sites.append((live, blocks, part, frames))
    total = sum(v[0] for v in by_part.values())
    per = args.per
    head = f"{'part':<40} {'bytes at peak':>14} {'blocks':>9}"
    if per:
        head += f" {'bytes/session':>14} {'blocks/session':>15}"
    print(head)
    for part, (live, blocks) in sorted(by_part.items(), key=lambda kv: -kv[1][0]):
        line = f"{part:<40} {live:>14,} {blocks:>9,}"
        if per:
            line += f" {live / per:>14,.0f} {blocks / per:>15.2f}"
        print(line)
    line = f"{'all':<40} {total:>14,} {sum(v[1] for v in by_part.values()):>9,}"
    if per:
        line += f" {total / per:>14,.0f}"
    print(line)
    if args.top:
        print()
        for live, blocks, part, frames in sorted(sites, key=lambda s: -s[0])[: args.top]:
            print(f"{live:>12,} B in {blocks:>7,} blocks  [{part}]")
            shown = [frame_name(f) for f in frames if "[root]" not in f][:14]
            for name in shown:
                print(f"      {name[:150]}")


if __name__ == "__main__":
    main()
