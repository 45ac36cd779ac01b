#!/usr/bin/env python3
"""scripts/bench security [RUNS]: DDS Security against plain, in the same run, per vendor
(Cyclone DDS, Fast DDS, mixed). One JSON object per line: lockstep steps/s and wall time of
fbl-lockstep / fbl-mixed (median of RUNS, default 3), the realtime control path p50 / p99 of
fbl-realtime (one run each, Cyclone DDS and Fast DDS); "baseline" is the plain figure, "ratio"
secure / plain. A keystore of its own in a temp directory (`marc security init | create`)."""
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

BIN = os.environ.get("MARC_BIN_DIR", os.path.join(os.path.dirname(__file__), "../../../build/bin"))
MARC = os.path.join(BIN, "marc")
DOMAIN = "178"


def launch(args, tmp):
    log_dir = tempfile.mkdtemp(dir=tmp)  # its own: a supervisor appends to the logs it finds
    t0 = time.monotonic()
    r = subprocess.run([MARC, "launch", *args, "--domain", DOMAIN, "--log-dir", log_dir],
                       capture_output=True, text=True, timeout=180)
    wall = time.monotonic() - t0
    if r.returncode != 0:
        sys.exit(f"bench security: marc launch {' '.join(args)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    plant = open(os.path.join(log_dir, "plant.log")).read()
    sps = re.search(r"\((\d+) steps/s\)", plant)
    cp = re.search(r"control path \(sensors published -> 4 commands back\) p50 (-?\d+) us p99 (-?\d+) us", plant)
    return wall, int(sps.group(1)) if sps else -1, (int(cp.group(1)), int(cp.group(2))) if cp else (-1, -1)


def line(metric, value, unit, baseline=None):
    o = {"suite": "security", "metric": metric, "value": value, "unit": unit}
    if baseline is not None:
        o["baseline"] = baseline
        o["ratio"] = round(value / baseline, 3) if baseline else None
    print(json.dumps(o), flush=True)


def steal():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    return v[7], sum(v)


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    s0 = steal()
    with tempfile.TemporaryDirectory(prefix="marc-bench-security-") as tmp:
        ks = os.path.join(tmp, "keys")
        for cmd in (["init", ks], ["create", ks, "fbl-lockstep"], ["create", ks, "fbl-mixed"],
                    ["create", ks, "fbl-realtime"]):
            subprocess.run([MARC, "security", *cmd], check=True, capture_output=True)
        logs = tmp
        for name, args in (("cyclonedds", ["fbl-lockstep", "--dds", "cyclonedds"]),
                           ("fastdds", ["fbl-lockstep", "--dds", "fastdds"]), ("mixed", ["fbl-mixed"])):
            got = {"plain": [], "secure": []}
            for _ in range(runs):  # plain and secure in turn: the same load for both
                for kind, extra in (("plain", []), ("secure", ["--keystore", ks])):
                    got[kind].append(launch(args + extra, logs))
            med = {k: (statistics.median(w for w, _, _ in v), statistics.median(s for _, s, _ in v))
                   for k, v in got.items()}
            line(f"{name}_lockstep_steps_per_s_secure", med["secure"][1], "steps/s", med["plain"][1])
            line(f"{name}_lockstep_mission_wall_secure", round(med["secure"][0], 3), "s", round(med["plain"][0], 3))
        for vendor in ("cyclonedds", "fastdds"):
            plain = launch(["fbl-realtime", "--dds", vendor], logs)[2]
            secure = launch(["fbl-realtime", "--dds", vendor, "--keystore", ks], logs)[2]
            line(f"{vendor}_realtime_control_path_p50_secure", secure[0], "us", plain[0])
            line(f"{vendor}_realtime_control_path_p99_secure", secure[1], "us", plain[1])
    s1 = steal()
    line("cpu_steal", round(100.0 * (s1[0] - s0[0]) / max(1, s1[1] - s0[1]), 1), "%")


if __name__ == "__main__":
    main()
