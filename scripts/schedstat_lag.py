#!/usr/bin/env python3
"""How far Linux's ``/proc/thread-self/schedstat`` lags behind the thread
CPU clock on a running thread (why uts measures CPU time with
``clock_gettime(CLOCK_THREAD_CPUTIME_ID)``, ``uts_mesh::cpu_clock``).

``schedstat_lag.py [RUNS] [BUSY_MS]``: RUNS busy loops of BUSY_MS each
(defaults 5 and 10); prints, per loop, the wall time, what schedstat's first
field grew by, and what ``time.thread_time()`` (the thread CPU clock) grew by.
"""

import sys
import time


def schedstat_s() -> float:
    with open("/proc/thread-self/schedstat") as f:
        return int(f.read().split()[0]) / 1e9


def main() -> int:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    busy = (float(sys.argv[2]) if len(sys.argv) > 2 else 10.0) / 1e3
    for _ in range(runs):
        s0, c0, w0 = schedstat_s(), time.thread_time(), time.perf_counter()
        while time.perf_counter() - w0 < busy:
            pass
        w, s, c = time.perf_counter() - w0, schedstat_s() - s0, time.thread_time() - c0
        print(f"wall {w * 1e3:.2f} ms, schedstat {s * 1e3:.2f} ms, thread CPU clock {c * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
