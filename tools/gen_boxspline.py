#!/usr/bin/env python3
"""Generate the exact tables behind core/fem/boxspline.c and core/fem/quadrature.c.

    python3 tools/gen_boxspline.py boxspline [--write]
    python3 tools/gen_boxspline.py quadrature [--write] [--maxdeg N] [--tries N]

(The quadrature generator lives here too only so that the two modules'
tables come from one script; it shares nothing with the box spline.)

boxspline: the centred quartic three-direction box spline M with direction
matrix {e1, e1, e2, e2, e1+e2, e1+e2} is built from its definition by
repeated directional convolution, starting from the characteristic function
of the unit square (the box spline of {e1, e2}):

    M_{X u {xi}}(x) = int_0^1 M_X(x - u xi) du.

Every step is exact (sympy rationals) on the three-direction mesh.  The
script then checks the facts the C tests rely on (node values 1/2 and 1/12,
partition of unity, symmetries, second moments, C2 continuity across every
mesh edge) and prints, for both triangle orientations, the 12 local pieces
as integer coefficients over one common denominator.

quadrature: fully symmetric triangle rules (orbits S3, S21, S111) with
positive weights and interior points.  A symmetric rule is exact for all
polynomials of degree <= d iff it is exact for the invariants e2^a e3^b,
2a + 3b <= d, so only those equations are solved: by damped Newton from
seeded random starts in double precision, then refined in 60-digit
arithmetic (mpmath) and checked there against every monomial x^a y^b.  The
table is printed with 21 significant digits so that the C compiler rounds
every entry correctly.  A full run takes a few minutes (degree 11).

With --write the generated block between the BEGIN/END GENERATED markers of
the C file is replaced in place; otherwise it goes to stdout.  The
quadrature search is randomised but seeded, so the output is reproducible.
"""

import argparse
import math
import os
import random
import re
import sys
from fractions import Fraction

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# ---------------------------------------------------------------------------
# Box spline
# ---------------------------------------------------------------------------

# Monomial order of the C table: by total degree, then decreasing power of s.
MONOMIALS = [(a, d - a) for d in range(5) for a in range(d, -1, -1)]


def boxspline_pieces():
    import sympy as sp

    X, Y, U = sp.symbols("x y u")

    def locate(px, py):
        i, j = math.floor(px), math.floor(py)
        s, t = px - i, py - j
        assert s != t and s != 0 and t != 0, "point on a mesh line"
        return (i, j, 0 if t < s else 1)

    def centroid(i, j, o):
        if o == 0:
            return Fraction(3 * i + 2, 3), Fraction(3 * j + 1, 3)
        return Fraction(3 * i + 1, 3), Fraction(3 * j + 2, 3)

    def convolve(f, xi):
        """g(x) = int_0^1 f(x - u xi) du for a mesh direction xi."""
        ex, ey = xi
        keys = list(f)
        i0 = min(k[0] for k in keys) - 1
        i1 = max(k[0] for k in keys) + 2
        j0 = min(k[1] for k in keys) - 1
        j1 = max(k[1] for k in keys) + 2
        g = {}
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for o in (0, 1):
                    cx, cy = centroid(i, j, o)
                    # Breakpoints u(x) where x - u xi crosses a mesh line.  In
                    # the interior of one triangle their order is fixed, so
                    # the order at the centroid holds for the whole piece.
                    bps = [(Fraction(0), sp.Integer(0)), (Fraction(1), sp.Integer(1))]
                    for k in range(math.floor(cx) - 2, math.floor(cx) + 3):
                        if ex:
                            u = (cx - k) / ex
                            if 0 < u < 1:
                                bps.append((u, (X - k) / ex))
                    for k in range(math.floor(cy) - 2, math.floor(cy) + 3):
                        if ey:
                            u = (cy - k) / ey
                            if 0 < u < 1:
                                bps.append((u, (Y - k) / ey))
                    if ex != ey:
                        d = ex - ey
                        c = cx - cy
                        for k in range(math.floor(c) - 2, math.floor(c) + 3):
                            u = (c - k) / d
                            if 0 < u < 1:
                                bps.append((u, (X - Y - k) / d))
                    bps.sort(key=lambda b: b[0])
                    acc = sp.Integer(0)
                    for (ua, ea), (ub, eb) in zip(bps, bps[1:]):
                        assert ua < ub
                        um = (ua + ub) / 2
                        src = locate(cx - um * ex, cy - um * ey)
                        if src not in f:
                            continue
                        integrand = f[src].subs({X: X - U * ex, Y: Y - U * ey}, simultaneous=True)
                        F = sp.integrate(sp.expand(integrand), U)
                        acc += F.subs(U, eb) - F.subs(U, ea)
                    acc = sp.expand(acc)
                    if acc != 0:
                        g[(i, j, o)] = acc
        return g

    # Box spline of {e1, e2}: the characteristic function of [0,1)^2.
    f = {(0, 0, 0): sp.Integer(1), (0, 0, 1): sp.Integer(1)}
    for xi in [(1, 1), (1, 0), (0, 1), (1, 1)]:
        f = convolve(f, xi)
    # Centre: the non-centred support is the sum of the six unit segments,
    # centred at half the sum of the directions, (2, 2).
    M = {}
    for (i, j, o), p in f.items():
        M[(i - 2, j - 2, o)] = sp.expand(p.subs({X: X + 2, Y: Y + 2}, simultaneous=True))
    return M, X, Y


def ring_offsets(orient):
    """The 12 control points of a triangle: the union of the 1-rings of its
    vertices, as offsets from the square's lower-left node, sorted by
    (dj, di) so that the order reads row by row from the bottom."""
    verts = [(0, 0), (1, 0), (1, 1)] if orient == 0 else [(0, 0), (1, 1), (0, 1)]
    ring = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)]
    pts = {(vx + rx, vy + ry) for vx, vy in verts for rx, ry in ring}
    return sorted(pts, key=lambda p: (p[1], p[0]))


def boxspline_check(M, X, Y):
    import sympy as sp

    def evalM(px, py):
        """M at a point; on mesh lines any adjacent piece gives the value
        (M is continuous), so take the piece just inside a nudged point."""
        qx, qy = Fraction(px) + Fraction(2, 10**6), Fraction(py) + Fraction(1, 10**6)
        i, j = math.floor(qx), math.floor(qy)
        s, t = qx - i, qy - j
        key = (i, j, 0 if t < s else 1)
        if key not in M:
            return sp.Integer(0)
        return M[key].subs({X: px, Y: py})

    assert len(M) == 24, len(M)
    assert evalM(0, 0) == sp.Rational(1, 2)
    for p in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)]:
        assert evalM(*p) == sp.Rational(1, 12), p
    for p in [(1, -1), (-1, 1), (2, 0), (0, 2), (2, 2), (2, 1), (1, 2)]:
        assert evalM(*p) == 0, p

    # Symmetries M(x,y) = M(-x,-y) = M(y,x) = M(x, x-y), piece by piece.
    def piece_at(px, py):
        i, j = math.floor(px), math.floor(py)
        s, t = px - i, py - j
        return M.get((i, j, 0 if t < s else 1), sp.Integer(0))

    from itertools import product
    for (i, j, o) in list(M):
        cx = Fraction(3 * i + (2 if o == 0 else 1), 3)
        cy = Fraction(3 * j + (1 if o == 0 else 2), 3)
        p = M[(i, j, o)]
        for (qx, qy), sub in [((-cx, -cy), {X: -X, Y: -Y}), ((cy, cx), {X: Y, Y: X}),
                              ((cx, cx - cy), {X: X, Y: X - Y})]:
            q = piece_at(qx, qy).subs(sub, simultaneous=True)
            assert sp.expand(p - q) == 0, ((i, j, o), sub)

    S, T = sp.symbols("s t")
    locals_ = {}
    for orient in (0, 1):
        offs = ring_offsets(orient)
        assert len(offs) == 12
        # exactly these 12 nodes have a nonzero piece on the triangle
        nz = [(-i, -j) for (i, j, o) in M if o == orient]
        assert sorted(nz, key=lambda p: (p[1], p[0])) == offs, (orient, nz)
        pieces = [sp.expand(M[(-di, -dj, orient)].subs({X: S - di, Y: T - dj}, simultaneous=True))
                  for (di, dj) in offs]
        assert sp.expand(sum(pieces) - 1) == 0
        # second moments sum_p B_p (p - y)(p - y)^T = (1/6)[[2,1],[1,2]]
        m11 = sp.expand(sum(b * (di - S) ** 2 for b, (di, dj) in zip(pieces, offs)))
        m12 = sp.expand(sum(b * (di - S) * (dj - T) for b, (di, dj) in zip(pieces, offs)))
        m22 = sp.expand(sum(b * (dj - T) ** 2 for b, (di, dj) in zip(pieces, offs)))
        m1 = sp.expand(sum(b * (di - S) for b, (di, dj) in zip(pieces, offs)))
        assert (m1, m11, m12, m22) == (0, sp.Rational(1, 3), sp.Rational(1, 6), sp.Rational(1, 3))
        locals_[orient] = (offs, pieces)

    # C2 across every interior edge of the support: along the edge the two
    # pieces and their first and second derivatives agree.
    def c2(p, q, line_sub):
        for dx, dy in product(range(3), range(3)):
            if dx + dy > 2:
                continue
            d = sp.diff(p - q, X, dx, Y, dy) if (dx or dy) else p - q
            assert sp.expand(d.subs(line_sub, simultaneous=True)) == 0

    zero = sp.Integer(0)
    for i in range(-3, 3):
        for j in range(-3, 3):
            lo, up = M.get((i, j, 0), zero), M.get((i, j, 1), zero)
            c2(lo, up, {Y: X - i + j})                       # diagonal
            c2(lo, M.get((i, j - 1, 1), zero), {Y: j})       # bottom edge
            c2(up, M.get((i - 1, j, 0), zero), {X: i})       # left edge
    return S, T, locals_


def boxspline_table():
    import sympy as sp

    M, X, Y = boxspline_pieces()
    S, T, locals_ = boxspline_check(M, X, Y)
    rows = {}
    den = 1
    for orient in (0, 1):
        offs, pieces = locals_[orient]
        rows[orient] = []
        for b in pieces:
            P = sp.Poly(b, S, T)
            co = [sp.Rational(P.coeff_monomial(S ** a * T ** c)) for a, c in MONOMIALS]
            assert sum(co[k] * S ** a * T ** c for k, (a, c) in enumerate(MONOMIALS)) - b == 0
            rows[orient].append(co)
            for c in co:
                den = sp.ilcm(den, sp.Rational(c).q)
    out = []
    out.append("/* Generated by tools/gen_boxspline.py boxspline: do not edit by hand. */")
    out.append("#define BS_DEN %d.0 /* common denominator of every coefficient */" % den)
    out.append("")
    out.append("/* Control-point offsets (di, dj) per orientation, sorted by (dj, di). */")
    out.append("static const int bs_off[2][LCEM_BS_NLOCAL][2] = {")
    for orient in (0, 1):
        offs = locals_[orient][0]
        out.append("    {" + ", ".join("{%d, %d}" % p for p in offs) + "},")
    out.append("};")
    out.append("")
    out.append("/* Numerators of the coefficients of s^a t^b in the order of bs_pow. */")
    out.append("static const double bs_coef[2][LCEM_BS_NLOCAL][BS_NMONO] = {")
    for orient in (0, 1):
        out.append("    {")
        offs = locals_[orient][0]
        for co, (di, dj) in zip(rows[orient], offs):
            nums = [int(c * den) for c in co]
            out.append("        {" + ", ".join("%d" % n for n in nums) + "}, /* (%d, %d) */" % (di, dj))
        out.append("    },")
    out.append("};")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# Quadrature
# ---------------------------------------------------------------------------

# Candidate orbit structures (n_S3, n_S21, n_S111) per degree, the smallest
# fully symmetric rules with positive weights and interior points that are
# known (Dunavant 1985; Xiao & Gimbutas 2010; Witherden & Vincent 2015), in
# the order they are tried.  Degree 3 has none with fewer than 6 points, so
# it is served by degree 4's rule.
STRUCTS = {
    1: [(1, 0, 0)],
    2: [(0, 1, 0)],
    4: [(0, 2, 0)],
    5: [(1, 2, 0)],
    6: [(0, 2, 1)],
    7: [(0, 3, 1)],
    8: [(1, 3, 1)],
    9: [(1, 4, 1)],
    10: [(1, 2, 3)],
    11: [(1, 5, 2), (1, 3, 3)],  # (1, 3, 3): none found in 20000 starts
    12: [(0, 5, 3), (0, 7, 2)],
}


def exps(d):
    return [(a, n - a) for n in range(d + 1) for a in range(n + 1)]


def dirichlet(p, q, r):
    """Mean of l1^p l2^q l3^r over a triangle: 2 p! q! r! / (p+q+r+2)!."""
    f = math.factorial
    return Fraction(2 * f(p) * f(q) * f(r), f(p + q + r + 2))


def invariant_exps(d):
    """(a, b) with 2a + 3b <= d: e2^a e3^b span the S3-invariant
    polynomials of degree <= d (e1 = l1 + l2 + l3 = 1)."""
    return [(a, b) for b in range(d // 3 + 1) for a in range((d - 3 * b) // 2 + 1)]


def invariant_moment(a, b):
    """Exact mean of e2^a e3^b, e2 = l1 l2 + l2 l3 + l3 l1, e3 = l1 l2 l3."""
    def mul(P, Q):
        R = {}
        for (p1, q1, r1), c1 in P.items():
            for (p2, q2, r2), c2 in Q.items():
                k = (p1 + p2, q1 + q2, r1 + r2)
                R[k] = R.get(k, 0) + c1 * c2
        return R
    e2 = {(1, 1, 0): 1, (0, 1, 1): 1, (1, 0, 1): 1}
    e3 = {(1, 1, 1): 1}
    P = {(0, 0, 0): 1}
    for _ in range(a):
        P = mul(P, e2)
    for _ in range(b):
        P = mul(P, e3)
    return sum(c * dirichlet(*k) for k, c in P.items())


def orbit_split(struct, p):
    """Parameters -> list of (kind, W, a, b): per S3 orbit W; per S21 (W, a)
    for the points (a, a, 1-2a); per S111 (W, a, b) for the 6 permutations
    of (a, b, 1-a-b).  W is the total weight of the orbit."""
    n0, n1, n2 = struct
    orbits, k = [], 0
    for _ in range(n0):
        orbits.append((0, p[k], None, None))
        k += 1
    for _ in range(n1):
        orbits.append((1, p[k], p[k + 1], None))
        k += 2
    for _ in range(n2):
        orbits.append((2, p[k], p[k + 1], p[k + 2]))
        k += 3
    return orbits


def e23(kind, a, b, one):
    """e2, e3 at the orbit's points and their derivatives w.r.t. a and b."""
    if kind == 0:
        return one / 3, one / 27, (), ()
    if kind == 1:
        c = one - 2 * a
        return (a * a + 2 * a * c, a * a * c, (2 - 6 * a,), (2 * a - 6 * a * a,))
    c = one - a - b
    return (a * b + b * c + c * a, a * b * c, (c - a, c - b), (b * (c - a), a * (c - b)))


def system(struct, p, E, mom, one):
    """Relative residuals r_i = sum W f_i / m_i - 1 of the invariant moment
    equations and their Jacobian."""
    r = [-one for _ in E]
    J = [[0 * one for _ in p] for _ in E]
    col = 0
    for kind, W, a, b in orbit_split(struct, p):
        e2, e3, d2, d3 = e23(kind, a, b, one)
        for i, ((ea, eb), m) in enumerate(zip(E, mom)):
            f = e2 ** ea * e3 ** eb
            r[i] += W * f / m
            J[i][col] = f / m
            for j in range(len(d2)):
                df = 0 * one
                if ea:
                    df += ea * e2 ** (ea - 1) * e3 ** eb * d2[j]
                if eb:
                    df += eb * e2 ** ea * e3 ** (eb - 1) * d3[j]
                J[i][col + 1 + j] = W * df / m
        col += 1 + (0 if kind == 0 else kind)
    return r, J


def solve(A, g):
    """A x = g by Gaussian elimination with partial pivoting (None if
    singular)."""
    n = len(g)
    M = [list(A[i]) + [g[i]] for i in range(n)]
    for c in range(n):
        piv = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[piv] = M[piv], M[c]
        if M[c][c] == 0:
            return None
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            if f:
                for k in range(c, n + 1):
                    M[r][k] -= f * M[c][k]
    x = [0] * n
    for i in range(n - 1, -1, -1):
        x[i] = (M[i][n] - sum(M[i][k] * x[k] for k in range(i + 1, n))) / M[i][i]
    return x


def newton_step(r, J, mu):
    """Minimum-norm damped Gauss-Newton step dx = -J^T (J J^T + mu I)^-1 r;
    it is Newton's step for a square system and still converges when there
    are more unknowns than equations (degree 7: a one-parameter family)."""
    m, n = len(J), len(J[0])
    A = [[sum(J[i][k] * J[j][k] for k in range(n)) + (mu if i == j else 0) for j in range(m)]
         for i in range(m)]
    y = solve(A, [-x for x in r])
    if y is None:
        return None
    return [sum(J[i][k] * y[i] for i in range(m)) for k in range(n)]


def norm2(r):
    return sum(x * x for x in r)


def iterate(struct, p, E, mom, one, iters, tol, mu):
    r, J = system(struct, p, E, mom, one)
    nr = norm2(r)
    for _ in range(iters):
        if nr < tol:
            break
        dx = newton_step(r, J, mu)
        if dx is None:
            return p, float("inf")
        # backtrack until the residual decreases
        lam = one
        while True:
            q = [x + lam * d for x, d in zip(p, dx)]
            rq, Jq = system(struct, q, E, mom, one)
            nq = norm2(rq)
            if nq < nr:
                break
            lam /= 2
            if lam < 1e-6:
                return p, nr
        p, r, J, nr = q, rq, Jq, nq
        mu = mu / 100
    return p, nr


def feasible(struct, p):
    for kind, W, a, b in orbit_split(struct, p):
        if not W > 0:
            return False
        if kind == 1 and not 0 < a < 0.5:
            return False
        if kind == 2 and not (a > 0 and b > 0 and 1 - a - b > 0):
            return False
    return True


def search(deg, struct, rng, tries, want=12):
    """Newton from random starts; of the first `want` admissible solutions
    keep the one whose points stay farthest from the edges (largest
    smallest barycentric coordinate).  Several rules of one structure often
    exist (degree 6 has at least two)."""
    E = invariant_exps(deg)
    mom = [float(invariant_moment(a, b)) for a, b in E]
    n0, n1, n2 = struct
    norb = n0 + n1 + n2
    best, best_margin, found = None, -1.0, 0
    for _ in range(tries):
        p = []
        for _ in range(n0):
            p.append(rng.uniform(0.3, 1.7) / norb)
        for _ in range(n1):
            p += [rng.uniform(0.3, 1.7) / norb, rng.uniform(0.0, 0.5)]
        for _ in range(n2):
            u, v = sorted([rng.random(), rng.random()])
            p += [rng.uniform(0.3, 1.7) / norb, u, v - u]
        p, nr = iterate(struct, p, E, mom, 1.0, 40, 1e-26, 1e-6)
        if nr < 1e-24 and feasible(struct, p):
            margin = min(min(l) for _, *l in points(struct, p, 1.0))
            if margin > best_margin + 1e-9:
                best, best_margin = p, margin
            found += 1
            if found >= want:
                break
    return best


def refine(deg, struct, p):
    import mpmath as mp

    E = invariant_exps(deg)
    mom = [mp.mpf(invariant_moment(a, b).numerator) / invariant_moment(a, b).denominator
           for a, b in E]
    q = [mp.mpf(x) for x in p]
    q, nr = iterate(struct, q, E, mom, mp.mpf(1), 30, mp.mpf(10) ** -110, mp.mpf(0))
    assert nr < mp.mpf(10) ** -100, (deg, nr)
    return q


def points(struct, q, one):
    """(w, l1, l2, l3) of every point, orbit by orbit."""
    pts = []
    for kind, W, a, b in orbit_split(struct, q):
        if kind == 0:
            pts.append((W, one / 3, one / 3, one / 3))
        elif kind == 1:
            c = one - 2 * a
            for l in [(a, a, c), (a, c, a), (c, a, a)]:
                pts.append((W / 3,) + l)
        else:
            c = one - a - b
            for l in [(a, b, c), (b, a, c), (a, c, b), (c, a, b), (b, c, a), (c, b, a)]:
                pts.append((W / 6,) + l)
    return pts


def canonical(struct, q):
    """Order orbits and coordinates so that the table does not depend on
    where the search happened to converge from."""
    orbits = orbit_split(struct, q)
    out = []
    for kind in (0, 1, 2):
        group = []
        for k, W, a, b in orbits:
            if k != kind:
                continue
            if kind == 0:
                group.append([W])
            elif kind == 1:
                group.append([W, a])
            else:
                lo, mid, _ = sorted([a, b, 1 - a - b])
                group.append([W, lo, mid])
        group.sort(key=lambda v: v[1:])
        out += [x for v in group for x in v]
    return out


def quadrature_table(maxdeg, tries):
    import mpmath as mp

    mp.mp.dps = 60
    rng = random.Random(20240611)
    out = ["/* Generated by tools/gen_boxspline.py quadrature: do not edit by hand. */"]
    rules = []
    for deg in sorted(STRUCTS):
        if deg > maxdeg:
            continue
        for struct in STRUCTS[deg]:
            p = search(deg, struct, rng, tries)
            if p is not None:
                break
        else:
            raise SystemExit("no rule found for degree %d (orbits tried: %s)" % (deg, STRUCTS[deg]))
        q = canonical(struct, refine(deg, struct, p))
        pts = points(struct, q, mp.mpf(1))
        # Independent check in 60 digits: every monomial of degree <= deg.
        for a, b in exps(deg):
            m = dirichlet(a, b, 0)
            s = sum(w * l1 ** a * l2 ** b for w, l1, l2, _ in pts)
            assert abs(s - mp.mpf(m.numerator) / m.denominator) < mp.mpf(10) ** -50, (deg, a, b)
        assert abs(sum(w for w, _, _, _ in pts) - 1) < mp.mpf(10) ** -50
        assert all(w > 0 and min(l) > 0 for w, *l in pts)
        n = len(pts)
        sys.stderr.write("degree %2d: %2d points, orbits %s, min weight %.3g, min bary %.3g\n" % (
            deg, n, struct, float(min(w for w, _, _, _ in pts)),
            float(min(min(l) for _, *l in pts))))
        name = "q%02d" % deg
        fmt = lambda v: mp.nstr(v, 21, min_fixed=-1, max_fixed=1, strip_zeros=False)
        out.append("")
        out.append("/* degree %d: %d points; orbits S3 x %d, S21 x %d, S111 x %d */" % ((deg, n) + struct))
        out.append("static const double %s_bary[%d * 3] = {" % (name, n))
        for _, l1, l2, l3 in pts:
            out.append("    %s, %s, %s," % (fmt(l1), fmt(l2), fmt(l3)))
        out.append("};")
        out.append("static const double %s_w[%d] = {" % (name, n))
        for w, _, _, _ in pts:
            out.append("    %s," % fmt(w))
        out.append("};")
        rules.append((deg, n, name))
    # the C lookup takes the first rule exact enough as the cheapest one
    assert all(r1[1] <= r2[1] for r1, r2 in zip(rules, rules[1:]))
    out.append("")
    out.append("/* Sorted by degree; a request is served by the first rule whose degree")
    out.append(" * is at least the requested one. */")
    out.append("static const lcem_quad_rule rules[] = {")
    for deg, n, name in rules:
        out.append("    {%d, %d, %s_bary, %s_w}," % (deg, n, name, name))
    out.append("};")
    return "\n".join(out) + "\n"


def write_block(path, text):
    with open(path) as fh:
        src = fh.read()
    pat = re.compile(r"(/\* BEGIN GENERATED \*/\n).*?(/\* END GENERATED \*/)", re.S)
    if not pat.search(src):
        raise SystemExit("%s has no BEGIN/END GENERATED markers" % path)
    src = pat.sub(lambda m: m.group(1) + text + m.group(2), src)
    with open(path, "w") as fh:
        fh.write(src)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["boxspline", "quadrature"])
    ap.add_argument("--write", action="store_true", help="update the C file in place")
    ap.add_argument("--maxdeg", type=int, default=max(STRUCTS))
    ap.add_argument("--tries", type=int, default=20000, help="random starts per orbit structure")
    args = ap.parse_args()
    if args.what == "boxspline":
        text = boxspline_table()
        path = os.path.join(ROOT, "core", "fem", "boxspline.c")
    else:
        text = quadrature_table(args.maxdeg, args.tries)
        path = os.path.join(ROOT, "core", "fem", "quadrature.c")
    if args.write:
        write_block(path, text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
