#!/usr/bin/env python3
"""Open-loop overload of a running patrol service: heavy requests arrive as a
Poisson process at multiples of the heavy capacity, whatever the service
answers, and each level reports goodput, the latency of the successes, the
shed rate, the server's peak resident memory and how long after the load a
normal request is back to its unloaded latency.

The capacity of a workload is the service's heavy workers divided by the
unloaded latency of its requests (measured first, one at a time), so a
level of 2.0 offers twice what the machine can finish.

Standard library only; see bench/overload.sh, which starts the service and
draws the curves (bench/overload_plot.py).
"""

import argparse
import concurrent.futures
import http.client
import json
import random
import statistics
import sys
import threading
import time

CIRCLE = {"type": "circle", "radius": 5}

# A simulation of 300 laps of the circle (about half a second alone), a
# state every 10 s.
SIMULATION = {
    "contour": CIRCLE,
    "samples": 40,
    "vicinity": {"diameter": 1.6},
    "robot": {"output_interval": 10},
    "end": {"laps": 300},
}

# A vicinity sweep: 20 laps at each of 20 diameters (about 0.6 s alone).
SWEEP = {
    "contour": CIRCLE,
    "samples": 40,
    "robot": {"k1": 1.5, "k2": 2.5},
    "diameter_min": 0.4,
    "diameter_max": 1.6,
    "steps": 20,
    "laps": 20,
}

# A light plan: 1,000 waypoints, answered on the async threads.
PLAN = {
    "contour": CIRCLE,
    "samples": 40,
    "vicinity": {"diameter": 1.6},
    "count": 1000,
}

REQUESTS = {
    "simulation": ("/v1/simulations", SIMULATION),
    "sweep": ("/v1/analysis/vicinity", SWEEP),
    "plan": ("/v1/plans", PLAN),
}

# Each workload: the heavy requests it draws from, and how many light plans
# arrive per heavy request.
WORKLOADS = {
    "sweep": (["sweep"], 0),
    "simulation": (["simulation"], 0),
    "mix": (["sweep", "simulation"], 10),
}


class Client:
    def __init__(self, host, port, timeout):
        self.host, self.port, self.timeout = host, port, timeout

    def post(self, name):
        """POSTs the named request; returns (status, seconds, retry_after)."""
        path, body = REQUESTS[name]
        data = json.dumps(body).encode()
        start = time.monotonic()
        conn = http.client.HTTPConnection(self.host, self.port, timeout=self.timeout)
        try:
            conn.request("POST", path, body=data, headers={"content-type": "application/json"})
            response = conn.getresponse()
            response.read()
            return response.status, time.monotonic() - start, response.getheader("retry-after")
        except (OSError, http.client.HTTPException):
            return 0, time.monotonic() - start, None
        finally:
            conn.close()


class RssSampler:
    """The server's resident set size, sampled every 50 ms; peak per window."""

    def __init__(self, pid):
        self.pid, self.peak, self.lock = pid, 0, threading.Lock()
        self.running = True
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def read(self):
        try:
            with open(f"/proc/{self.pid}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        return int(line.split()[1]) * 1024
        except OSError:
            pass
        return 0

    def run(self):
        while self.running:
            rss = self.read()
            with self.lock:
                self.peak = max(self.peak, rss)
            time.sleep(0.05)

    def take_peak(self):
        with self.lock:
            peak, self.peak = self.peak, self.read()
        return peak

    def stop(self):
        self.running = False
        self.thread.join()


def unloaded(client, name, runs):
    times = []
    for _ in range(runs):
        status, seconds, _ = client.post(name)
        if status != 200:
            sys.exit(f"unloaded {name}: status {status}")
        times.append(seconds)
    return statistics.median(times)


def percentile(values, q):
    if not values:
        return None
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def recovery(client, name, normal, limit):
    """Seconds from now until a request of `name` succeeds within 1.25x its
    unloaded latency `normal` (None if not within `limit` seconds)."""
    start = time.monotonic()
    while time.monotonic() - start < limit:
        sent = time.monotonic()
        status, seconds, _ = client.post(name)
        if status == 200 and seconds <= 1.25 * normal:
            return sent - start
        time.sleep(0.05)
    return None


def run_level(client, pool, workload, level, capacity, duration, rng):
    heavy, light_per_heavy = WORKLOADS[workload]
    rate = level * capacity
    end = time.monotonic() + duration
    futures = []
    t = time.monotonic()
    while True:
        t += rng.expovariate(rate)
        if t >= end:
            break
        time.sleep(max(0.0, t - time.monotonic()))
        futures.append((True, pool.submit(client.post, rng.choice(heavy))))
        for _ in range(light_per_heavy):
            futures.append((False, pool.submit(client.post, "plan")))
    return futures


def summarise(futures, duration):
    heavy = [f.result() for is_heavy, f in futures if is_heavy]
    light = [f.result() for is_heavy, f in futures if not is_heavy]
    ok = [s for status, s, _ in heavy if status == 200]
    shed = [status for status, _, retry in heavy if status in (429, 503) and retry]
    other = [status for status, _, _ in heavy if status not in (200, 429, 503)]
    light_ok = [s for status, s, _ in light if status == 200]
    return {
        "offered": len(heavy),
        "succeeded": len(ok),
        "goodput_per_s": len(ok) / duration,
        "p50_s": percentile(ok, 0.5),
        "p99_s": percentile(ok, 0.99),
        "shed": len(shed),
        "shed_rate": len(shed) / len(heavy) if heavy else 0.0,
        "shed_without_retry_after": len(
            [1 for status, _, retry in heavy if status in (429, 503) and not retry]
        ),
        "other_failures": len(other),
        "other_statuses": sorted(set(other)),
        "light_offered": len(light),
        "light_succeeded": len(light_ok),
        "light_p99_s": percentile(light_ok, 0.99),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--addr", required=True, help="HOST:PORT of the HTTP listener")
    p.add_argument("--pid", type=int, required=True, help="the server's PID, for its memory")
    p.add_argument("--workers", type=int, required=True, help="the service's heavy workers")
    p.add_argument("--duration", type=float, default=60)
    p.add_argument("--levels", default="0.5,1,2,3,4")
    p.add_argument("--workloads", default="sweep,simulation,mix")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True, help="where the figures go, as JSON")
    args = p.parse_args()

    host, port = args.addr.rsplit(":", 1)
    client = Client(host, int(port), timeout=120)
    rng = random.Random(args.seed)
    sampler = RssSampler(args.pid)
    levels = [float(x) for x in args.levels.split(",")]
    results = {"workers": args.workers, "duration_s": args.duration, "workloads": {}}
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=512)

    for workload in args.workloads.split(","):
        heavy, _ = WORKLOADS[workload]
        normal = {name: unloaded(client, name, 5) for name in heavy}
        mean_time = statistics.mean(normal.values())
        capacity = args.workers / mean_time
        probe = heavy[0]
        print(
            f"{workload}: unloaded {', '.join(f'{n} {t * 1000:.0f} ms' for n, t in normal.items())};"
            f" capacity {capacity:.2f} heavy requests/s",
            flush=True,
        )
        rows = []
        for level in levels:
            sampler.take_peak()
            futures = run_level(client, pool, workload, level, capacity, args.duration, rng)
            back = recovery(client, probe, normal[probe], 60)
            for _, f in futures:
                f.result()
            row = summarise(futures, args.duration)
            row.update(
                level=level,
                offered_per_s=row["offered"] / args.duration,
                goodput_of_capacity=row["goodput_per_s"] / capacity,
                peak_rss_bytes=sampler.take_peak(),
                recovery_s=back,
            )
            rows.append(row)
            p99 = row["p99_s"]
            print(
                f"  {level:.1f}x: offered {row['offered_per_s']:.2f}/s, goodput "
                f"{row['goodput_per_s']:.2f}/s ({row['goodput_of_capacity'] * 100:.0f}% of capacity), "
                f"p50 {(row['p50_s'] or 0) * 1000:.0f} ms, p99 {(p99 or 0) * 1000:.0f} ms "
                f"({(p99 or 0) / mean_time:.2f}x unloaded), shed {row['shed_rate'] * 100:.0f}%, "
                f"other failures {row['other_failures']} {row['other_statuses']}, "
                f"light {row['light_succeeded']}/{row['light_offered']}, "
                f"peak RSS {row['peak_rss_bytes'] / 2**20:.0f} MiB, "
                f"back to normal {'never' if back is None else f'{back:.2f} s'}",
                flush=True,
            )
        results["workloads"][workload] = {
            "unloaded_s": normal,
            "capacity_per_s": capacity,
            "levels": rows,
        }
    sampler.stop()
    pool.shutdown()
    with open(args.out, "w") as f:
        json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
