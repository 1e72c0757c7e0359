"""What 8-bit hardware filter weights and f16 storage cost a Psi table.

    python3 docs/scripts/gpu_filtering.py tables/default-512.psit tables/moreland-512.psit

For 200,000 random points in random cells (fixed seed), compares bilinear
interpolation with exact weights against weights rounded to 1/256, as GPU
texture units do, and reports the f16 rounding of the stored values.
"""
import struct, sys
import numpy as np

for name in sys.argv[1:]:
    b = open(name, "rb").read()
    w, h = struct.unpack_from("<II", b, 16)
    bits, = struct.unpack_from("<I", b, 24)
    v = np.frombuffer(b, "<f4" if bits == 32 else "<f2", offset=128).reshape(h, w).astype(np.float64)
    step = max(np.abs(np.diff(v, axis=1)).max(), np.abs(np.diff(v, axis=0)).max())
    rng = np.random.default_rng(1)
    n = 200_000
    i, j = rng.integers(0, w - 1, n), rng.integers(0, h - 1, n)
    fx, fy = rng.random(n), rng.random(n)
    def bilinear(fx, fy):
        return ((1 - fy) * ((1 - fx) * v[j, i] + fx * v[j, i + 1])
                + fy * ((1 - fx) * v[j + 1, i] + fx * v[j + 1, i + 1]))
    q = lambda f: np.round(f * 256) / 256
    e = np.abs(bilinear(fx, fy) - bilinear(q(fx), q(fy)))
    f16 = np.abs(v.astype(np.float16).astype(np.float64) - v).max()
    print(f"{name}: largest texel step {step:.2e}; 8-bit weights: max {e.max():.2e}, "
          f"rms {np.sqrt((e ** 2).mean()):.2e}; f16 rounding of entries: max {f16:.2e}")
