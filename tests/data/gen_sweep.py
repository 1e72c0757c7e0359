"""A second, independent set of Psi values for psi's own tests (not the shared reference).

Points: the boundary of every method switch in psi_lookup::exact (T = (a+b)/2 near 1,
a ~ b at every scale, one argument zero, extreme ratios) and a log-uniform cloud over
[1e-8, 1e8]^2. Values from mpmath quadrature at 50 digits, split at the integrand's
scale, cross-checked against the closed form at 50 digits.

    python3 gen_sweep.py SEED N OUT.csv
"""
import sys, random
import mpmath as mp

mp.mp.dps = 50

def psi_closed(a, b):
    a = mp.mpf(a); b = mp.mpf(b)
    if a == b:
        return mp.mpf(1) if a == 0 else -mp.expm1(-a) / a
    k = mp.sqrt(abs(a - b) / 2)
    if a > b:
        x0, x1 = b / (2 * k), a / (2 * k)
        return mp.sqrt(mp.pi) / (2 * k) * mp.exp(x0 ** 2) * (mp.erfc(x0) - mp.erfc(x1))
    y0, y1 = b / (2 * k), a / (2 * k)
    return mp.sqrt(mp.pi) / (2 * k) * mp.exp(-y0 ** 2) * (mp.erfi(y0) - mp.erfi(y1))

def psi_quad(a, b):
    a = mp.mpf(a); b = mp.mpf(b)
    f = lambda u: mp.exp(-b * u + (b - a) / 2 * u * u)
    # the integrand lives on u < ~40/max(b, sqrt(a)); split there
    s = 1 / max(mp.mpf(1), b, mp.sqrt(a))
    pts = sorted(set([mp.mpf(0)] + [min(mp.mpf(1), s * c) for c in (1, 4, 16, 64)] + [mp.mpf(1)]))
    return mp.quad(f, pts)

def points(seed, n):
    r = random.Random(seed)
    f32 = lambda v: float(mp.mpf(v))  # plain doubles; exact.rs takes f64
    pts = []
    for _ in range(n // 5):                      # T straddling 1 with every split of a+b
        t = 1 + r.uniform(-1e-3, 1e-3) * r.choice([1, 1e-6])
        w = r.random()
        pts.append((2 * t * w, 2 * t * (1 - w)))
    for _ in range(n // 5):                      # near the diagonal, all scales
        a = 10 ** r.uniform(-8, 8)
        pts.append((a, a * (1 + r.choice([-1, 1]) * 10 ** r.uniform(-12, 0))))
    for _ in range(n // 5):                      # extreme ratios
        big, small = 10 ** r.uniform(0, 8), 10 ** r.uniform(-8, 0)
        pts.append((big, small) if r.random() < 0.5 else (small, big))
    for _ in range(n // 10):                     # one argument zero
        v = 10 ** r.uniform(-8, 8)
        pts.append((v, 0.0) if r.random() < 0.5 else (0.0, v))
    while len(pts) < n:                          # log-uniform cloud
        pts.append((10 ** r.uniform(-8, 8), 10 ** r.uniform(-8, 8)))
    return pts

if __name__ == "__main__":
    seed, n, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    worst = mp.mpf(0)
    with open(out, "w") as f:
        f.write("tau_back_d,tau_front_d,psi\n")
        for a, b in points(seed, n):
            q, c = psi_quad(a, b), psi_closed(a, b)
            worst = max(worst, abs(q - c) / c)
            f.write(f"{a!r},{b!r},{mp.nstr(c, 25, strip_zeros=False)}\n")
    print("max relative |quad - closed|:", mp.nstr(worst, 5), file=sys.stderr)
