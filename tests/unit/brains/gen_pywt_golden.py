#!/usr/bin/python3
"""Golden values for the brains' DWT tests, computed with PyWavelets in the test setup (the
ctest fixture test brains.pywt_golden runs this script; the wavelet tests require it).

Writes a plain-text file: one block per case
  case <name> <mode> <n> <level>
  x <n values>
  c <values>          (one line per coefficient vector, pywt.wavedec order cA_L, cD_L .. cD_1)
  rec <n values>      (pywt.waverec(coeffs)[:n])
  den <sigma> <thr> <n values>   (wavedec, soft-threshold details with the universal threshold,
                                  sigma from median|cD1 of db1| / 0.6745, waverec) - symmetric only
  end
"""
import os
import sys
import warnings

# A stale file must not outlive a failed run (e.g. python3-pywt missing): remove it first.
if len(sys.argv) == 2 and os.path.exists(sys.argv[1]):
    os.remove(sys.argv[1])

import numpy as np  # noqa: E402
import pywt  # noqa: E402

warnings.filterwarnings("ignore")


def signals(rng):
    yield "randn64", rng.standard_normal(64)
    yield "randn37", rng.standard_normal(37)
    yield "randn100", rng.standard_normal(100)
    yield "randn128", 3.0 * rng.standard_normal(128) + 5.0
    t = np.arange(64) * 0.01
    yield "sine64", np.sin(2 * np.pi * 2.0 * t) + 0.2 * rng.standard_normal(64)
    yield "ramp64", 2.0 * t + 10.0
    yield "step64", np.where(np.arange(64) < 30, 25.0, 0.0)
    yield "wheel64", 25.0 + 5.0 * np.sin(2 * np.pi * 0.2 * t) + 0.5 * rng.standard_normal(64)
    yield "short16", rng.standard_normal(16)


def fmt(v):
    return " ".join(repr(float(a)) for a in v)


def main(path):
    rng = np.random.default_rng(20130101)
    out = []
    for name, x in signals(rng):
        for mode in ("symmetric", "periodization"):
            n = len(x)
            level = 4 if n >= 32 else 1
            if mode == "periodization" and n % (1 << level) != 0:
                continue
            coeffs = pywt.wavedec(x, "db4", mode=mode, level=level)
            rec = pywt.waverec(coeffs, "db4", mode=mode)[:n]
            out.append(f"case {name} {mode} {n} {level}")
            out.append("x " + fmt(x))
            for c in coeffs:
                out.append("c " + fmt(c))
            out.append("rec " + fmt(rec))
            if mode == "symmetric":
                _, d1 = pywt.dwt(x, "db1", mode=mode)
                sigma = np.median(np.abs(d1)) / 0.6745
                thr = sigma * np.sqrt(2.0 * np.log(n))
                # explicit soft threshold: pywt.threshold(.., 0, "soft") misbehaves for thr = 0 (step64)
                den = [coeffs[0]] + [np.sign(c) * np.maximum(np.abs(c) - thr, 0.0) for c in coeffs[1:]]
                clean = pywt.waverec(den, "db4", mode=mode)[:n]
                out.append(f"den {sigma!r} {thr!r} " + fmt(clean))
            out.append("end")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(tmp, path)  # whole or absent
    print(f"{path}: {sum(1 for line in out if line.startswith('case '))} cases (PyWavelets {pywt.__version__})")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: gen_pywt_golden.py OUTPUT_FILE")
    main(sys.argv[1])
