#!/usr/bin/env python3
"""Error in ulps against the exact value (mpmath, 40 digits) of the lines
`range x vexp(x) libm(x)` that `crates/core/examples/vexp_points.rs` prints;
per range: the largest error of each and how many results are not correctly
rounded (error > 0.5 ulp). The ulp is that of the double nearest the exact
value (for a subnormal result, the subnormal spacing)."""
import collections
import math
import sys

import mpmath as mp

mp.mp.dps = 40
stats = collections.OrderedDict()
for line in sys.stdin:
    rng, x, ours, ref = line.split()
    x, ours, ref = float(x), float(ours), float(ref)  # the doubles, exactly
    exact = mp.exp(mp.mpf(x))
    ulp = math.ulp(float(exact)) if float(exact) > 0 else 5e-324
    e_ours = float(abs(mp.mpf(ours) - exact) / ulp)
    e_ref = float(abs(mp.mpf(ref) - exact) / ulp)
    s = stats.setdefault(rng, [0.0, 0.0, 0, 0, 0])
    s[0] = max(s[0], e_ours)
    s[1] = max(s[1], e_ref)
    s[2] += e_ours > 0.5
    s[3] += e_ref > 0.5
    s[4] += 1
for rng, (mo, ml, no, nl, n) in stats.items():
    print(f"{rng}: vexp max {mo:.3f} ulp, {no} of {n} not correctly rounded; "
          f"libm max {ml:.3f} ulp, {nl} not correctly rounded")
