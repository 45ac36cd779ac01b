#!/usr/bin/env python3
"""scripts/bench bridge [RUNS]: `marc bridge` on a realtime system at 100 Hz (fbl-realtime,
Cyclone DDS), one Foxglove WebSocket client of the protocol's own library subscribed to every
channel (tests/tools/mcap_node/bridge_client.mjs measure). One JSON object per line, medians over
RUNS (default 3): messages/s delivered to the client; the latency from the bridge's DDS
reception to the client's arrival (p50, p99, per run) for the estimate; the bridge's CPU in % of
one core, with `marc record` of the same run as its baseline (same readers, a file instead of
a socket); the CPU steal of the machine over the runs."""
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../..")
BIN = os.environ.get("MARC_BIN_DIR", os.path.join(ROOT, "build/bin"))
MARC = os.path.join(BIN, "marc")
NODE_SRC = os.path.join(ROOT, "tests/tools/mcap_node")
NODE_WORK = os.path.join(ROOT, "build/bench_bridge_node")
DOMAIN = "179"
TICK = os.sysconf("SC_CLK_TCK")


def line(metric, value, unit, baseline=None):
    o = {"suite": "bridge", "metric": metric, "value": value, "unit": unit}
    if baseline is not None:
        o["baseline"] = baseline
        o["ratio"] = round(value / baseline, 3) if baseline else None
    print(json.dumps(o), flush=True)


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def steal():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    return v[7], sum(v)


def prepare_node():
    os.makedirs(NODE_WORK, exist_ok=True)
    for f in ("package.json", "package-lock.json", "mcap_common.mjs", "bridge_client.mjs"):
        shutil.copy(os.path.join(NODE_SRC, f), NODE_WORK)
    if not os.path.isdir(os.path.join(NODE_WORK, "node_modules/@foxglove/ws-protocol")):
        subprocess.run(["npm", "ci", "--no-audit", "--no-fund", "--ignore-scripts"], cwd=NODE_WORK, check=True,
                       stdout=subprocess.DEVNULL)


def wait_for(path, pattern, limit):
    end = time.monotonic() + limit
    while time.monotonic() < end:
        m = re.search(pattern, open(path).read()) if os.path.exists(path) else None
        if m:
            return m
        time.sleep(0.05)
    sys.exit(f"bench bridge: '{pattern}' not in {path}:\n" + (open(path).read() if os.path.exists(path) else ""))


def one_run(tmp, k):
    berr, rerr = os.path.join(tmp, f"bridge{k}.err"), os.path.join(tmp, f"rec{k}.err")
    bridge = subprocess.Popen([MARC, "bridge", "--dds", "cyclonedds", "--domain", DOMAIN, "--port", "0",
                               "--duration", "120"], stdout=subprocess.DEVNULL, stderr=open(berr, "w"))
    rec = subprocess.Popen([MARC, "record", "--out", os.path.join(tmp, f"run{k}.mcap"), "--dds", "cyclonedds",
                            "--domain", DOMAIN, "--duration", "120"], stdout=subprocess.DEVNULL,
                           stderr=open(rerr, "w"))
    port = wait_for(berr, r"on ws://127\.0\.0\.1:(\d+)", 20).group(1)
    wait_for(rerr, r"marc record: domain", 20)
    out = os.path.join(tmp, f"client{k}.json")
    client = subprocess.Popen(["node", os.path.join(NODE_WORK, "bridge_client.mjs"), "measure",
                               f"ws://127.0.0.1:{port}", "*"], stdout=open(out, "w"), stderr=subprocess.PIPE)
    time.sleep(1)
    b0, r0, s0, w0 = cpu_s(bridge.pid), cpu_s(rec.pid), *steal()
    t0 = time.monotonic()
    launch = subprocess.run([MARC, "launch", "fbl-realtime", "--domain", DOMAIN, "--log-dir",
                             tempfile.mkdtemp(dir=tmp)], capture_output=True, text=True, timeout=180)
    wall = time.monotonic() - t0
    b1, r1, s1, w1 = cpu_s(bridge.pid), cpu_s(rec.pid), *steal()
    if launch.returncode != 0:
        sys.exit(f"bench bridge: marc launch fbl-realtime failed ({launch.returncode}):\n{launch.stdout}{launch.stderr}")
    if client.wait(timeout=60) != 0:
        sys.exit("bench bridge: the client failed:\n" + client.stderr.read().decode())
    for p in (bridge, rec):
        p.send_signal(2)
        p.wait(timeout=30)
    got = json.load(open(out))
    arrive = [int(m["arrive_ns"]) for m in got["messages"]]
    est = sorted((int(m["arrive_ns"]) - int(m["receive_ns"])) / 1e6 for m in got["messages"]
                 if m["topic"] == "marc/estimation/state")
    secs = (max(arrive) - min(arrive)) / 1e9 if arrive else 0
    return {
        "rate": len(arrive) / secs if secs else 0,
        "est_rate": len(est) / secs if secs else 0,
        "p50": est[len(est) // 2] if est else -1,
        "p99": est[min(len(est) - 1, int(0.99 * len(est)))] if est else -1,
        "bridge_cpu": 100 * (b1 - b0) / wall,
        "rec_cpu": 100 * (r1 - r0) / wall,
        "steal": (s1 - s0, w1 - w0),
    }


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    prepare_node()
    with tempfile.TemporaryDirectory() as tmp:
        rs = [one_run(tmp, k) for k in range(runs)]
    med = lambda key: round(statistics.median(r[key] for r in rs), 3)
    line("messages_per_s_to_one_client", med("rate"), "1/s")
    line("estimate_messages_per_s", med("est_rate"), "1/s")
    line("estimate_latency_p50", med("p50"), "ms")
    line("estimate_latency_p99", med("p99"), "ms")
    line("bridge_cpu", med("bridge_cpu"), "% of a core", med("rec_cpu"))
    st = sum(r["steal"][0] for r in rs) / max(1, sum(r["steal"][1] for r in rs))
    line("cpu_steal", round(100 * st, 2), "%")


if __name__ == "__main__":
    main()
