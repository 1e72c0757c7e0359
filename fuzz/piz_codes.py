#!/usr/bin/env python3
"""How much searching honest PIZ Huffman codes cause (session 11, finding 49).

    python3 fuzz/piz_codes.py

The `exr` crate (as OpenEXR's `hufDecode`) finds a code longer than 14 bits
by comparing it with every long code under its first 14 bits. psi-lookup
refuses a PIZ chunk when `bits / 15 × (most long codes under one prefix)`,
a bound on those comparisons, passes 64 per decoded value
(`format::exr::piz_code`). This builds the Huffman codes an encoder
would (the two least frequent merged first, as OpenEXR's
`hufBuildEncTable`; canonical codes as its `hufCanonicalCodeTable`) for
skewed frequency distributions over the 65,536 symbols and the run symbol
(geometric, Fibonacci, Zipf, one value and many singletons), at 2^13, 2^17
and 2^19 values (2^19: a 32-line chunk of an 8,192-wide FLOAT table, the
largest psi-lookup reads), and prints each code's bound per value. The
largest seen was 24; a random 4,096² table that OpenEXR wrote has 15.
"""
import heapq
import itertools
import random


def lengths(freqs):
    """Each symbol's Huffman code length."""
    heap = [(f, i) for i, f in enumerate(freqs) if f > 0]
    count = itertools.count(len(freqs))
    heapq.heapify(heap)
    parent = {}
    while len(heap) > 1:
        a, b = heapq.heappop(heap), heapq.heappop(heap)
        k = next(count)
        parent[a[1]] = parent[b[1]] = k
        heapq.heappush(heap, (a[0] + b[0], k))
    out = {}
    for i, f in enumerate(freqs):
        if f > 0:
            d, x = 0, i
            while x in parent:
                x, d = parent[x], d + 1
            out[i] = d
    return out


def most_under_a_prefix(code_lengths):
    """The most codes longer than 14 bits under one 14-bit prefix, with
    OpenEXR's canonical codes (the longest first, from 0, in symbol order)."""
    first = [0] * 64
    for length in code_lengths.values():
        first[length] += 1
    code = 0
    for length in range(63, 0, -1):
        first[length], code = code, (code + first[length]) >> 1
    under = {}
    for symbol in sorted(code_lengths):
        length = code_lengths[symbol]
        c = first[length]
        first[length] += 1
        if length > 14:
            under[c >> (length - 14)] = under.get(c >> (length - 14), 0) + 1
    return max(under.values(), default=0)


def distribution(rng, kind, n, symbols=65536):
    if kind == 0:  # geometric
        r = rng.uniform(0.3, 0.99)
        f = [n * (1 - r) * r**i for i in range(symbols)]
    elif kind == 1:  # a Fibonacci head, then singletons
        fib = [1, 1]
        while len(fib) < 40:
            fib.append(fib[-1] + fib[-2])
        k = rng.randint(5, 28)
        f = fib[:k][::-1] + [1] * (symbols - k)
    elif kind == 2:  # Zipf
        a = rng.uniform(0.3, 3)
        f = [1 / (i + 1) ** a for i in range(symbols)]
    else:  # one value and m singletons
        m = rng.randint(100, symbols - 1)
        f = [n] + [1] * m + [0] * (symbols - m - 1)
    total = sum(f)
    f = [int(round(x * n / total)) for x in f]
    f = [x if x > 0 else (1 if kind != 0 else 0) for x in f]
    return f + [1]  # the run symbol


def main():
    rng = random.Random(1)
    worst = 0.0
    for n in [1 << 13, 1 << 17, 1 << 19]:
        for trial in range(80):
            kind = trial % 4
            freqs = distribution(rng, kind, n)
            code_lengths = lengths(freqs)
            most = most_under_a_prefix(code_lengths)
            bits = sum(freqs[s] * code_lengths[s] for s in code_lengths)
            values = sum(freqs)
            per_value = (bits // 15) * most / values
            worst = max(worst, per_value)
            print(f"{values:7} values, kind {kind}: {most:3} codes under a prefix, "
                  f"{bits / values:5.2f} bits a value, bound {per_value:5.1f} a value")
    print(f"largest bound: {worst:.1f} comparisons a value (psi-lookup refuses above 64)")


if __name__ == "__main__":
    main()
