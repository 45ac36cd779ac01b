import numpy as np
from scipy import signal
fs=100.0
for rp in (0.1,0.5,1.0):
    n, wn = signal.ellipord(30, 40, rp, 60, fs=fs)
    print("rp",rp,"order",n, wn)
rp=0.1
n, wn = signal.ellipord(30, 40, rp, 60, fs=fs)
sos = signal.ellip(n, rp, 60.5, 30.0, btype='low', output='sos', fs=fs)
np.set_printoptions(precision=17)
for s in sos: print(", ".join(repr(float(v)) for v in s))
w, h = signal.sosfreqz(sos, worN=20000, fs=fs)
mag=20*np.log10(np.abs(h)+1e-300)
pb = w<=30
print("ripple", mag[pb].max()-mag[pb].min(), "max", mag[pb].max(), "min", mag[pb].min())
print("stop max", mag[w>=40].max(), "at 40", mag[np.argmin(abs(w-40))])
b,a = signal.sos2tf(sos)
wg, gd = signal.group_delay((b,a), w=np.array([0.1,5,10,20,25,30]), fs=fs)
print("gd samples", gd)
