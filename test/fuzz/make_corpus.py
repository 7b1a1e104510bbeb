#!/usr/bin/env python3
"""Writes the seed corpora test/fuzz/corpus/<target>/ (committed; rerun after
changing the input format in fuzz_inputs.h). No dependencies beyond Python 3."""
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
SRID = 28992
Z, M, S = 0x80000000, 0x40000000, 0x20000000


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(bytes(data))


# ---- fuzz_wkb: (E)WKB, little endian unless said otherwise ----
def hdr(t, srid=None, be=False):
    if srid is not None:
        t |= S
    out = struct.pack(">BI" if be else "<BI", 0 if be else 1, t)
    if srid is not None:
        out += struct.pack(">I" if be else "<I", srid)
    return out


def pts(ps, be=False, dims=2):
    f = ">" if be else "<"
    out = struct.pack(f + "I", len(ps))
    for p in ps:
        out += struct.pack(f + "d" * dims, *(list(p) + [7.0] * (dims - len(p))))
    return out


wkb = {
    "point_ewkb": hdr(1, SRID) + struct.pack("<dd", 85170.5, 446550.25),
    "point_iso_z_be": hdr(1001, be=True) + struct.pack(">ddd", 1, 2, 3),
    "point_empty": hdr(1, SRID) + struct.pack("<dd", math.nan, math.nan),
    "linestring_ewkb": hdr(2, SRID) + pts([(0, 0), (10, 0), (10, 10)]),
    "linestring_zm_iso": hdr(3002) + pts([(0, 0, 1, 2), (1, 1, 3, 4)], dims=4),
    "linestring_ewkb_z_be": hdr(2 | Z, SRID, be=True) + pts([(0, 0, 5), (3, 4, 6)], be=True, dims=3),
    "multilinestring": hdr(5, SRID) + struct.pack("<I", 2) + hdr(2) + pts([(0, 0), (1, 1)]) + hdr(2) + pts([(1, 1), (2, 0)]),
    "polygon": hdr(3, SRID) + struct.pack("<I", 2) + pts([(0, 0), (4, 0), (4, 4), (0, 0)]) + pts([(1, 1), (2, 1), (2, 2), (1, 1)]),
    "multipolygon": hdr(6, SRID) + struct.pack("<I", 1) + hdr(3) + struct.pack("<I", 1) + pts([(0, 0), (1, 0), (0, 1), (0, 0)]),
    "collection": hdr(7, SRID) + struct.pack("<I", 3) + hdr(1) + struct.pack("<dd", 1, 2) + hdr(2) + pts([(0, 0), (5, 5)])
    + hdr(4) + struct.pack("<I", 1) + hdr(1) + struct.pack("<dd", 3, 4),
    "circularstring": hdr(8, SRID) + pts([(0, 0), (1, 1), (2, 0)]),
    "huge_count": hdr(2, SRID) + struct.pack("<I", 0x80000000) + struct.pack("<dd", 0, 0),
    "nan_coordinate": hdr(2, SRID) + pts([(0, 0), (math.inf, 1)]),
}
for name, data in wkb.items():
    write("fuzz_wkb", name, data)


# ---- fuzz_pipeline: the byte format of fuzz_inputs.h ----
def c(v):
    """a coordinate byte: integer part 0..15 plus an optional fraction code"""
    frac = {0: 0, 0.5: 8, 0.001: 9, -0.001: 10, 0.25: 11, 0.0005: 13, 0.999: 14, 0.1: 15}
    i = int(math.floor(v + 1e-9)) if v >= 0 else 0
    f = round(v - i, 4)
    return (frac[f] << 4) | i


def rect(x0, y0, x1, y1):
    return [3, c(x0), c(y0), c(x1), c(y1)]


def line(*ps):
    assert 2 <= len(ps) <= 5
    out = [(len(ps) - 2) << 3]
    for x, y in ps:
        out += [c(x), c(y)]
    return out


def parcel(x, y, culture=0, codes=(), dup=False):
    """culture: 0 other, 1 road, 2 water, 3 NULL; codes: indices into kCodes"""
    code_bits = 0
    for k, i in enumerate(codes):
        code_bits |= i << (2 * k)
    return [5 | ((31 << 3) if dup else 0), c(x), c(y), culture | (len(codes) << 2), code_bits]


def header(b0=0, steiner=0, false2=0, snap=0, offset=0, cancel_at=None, b3=0):
    b2 = snap | (offset << 3) | (0xC0 if cancel_at is not None else 0)
    return [b0, steiner | (false2 << 4), b2, cancel_at if cancel_at is not None else b3]


road_t = (rect(0, 0, 15, 15) + line((0, 6), (15, 6)) + line((0, 9), (15, 9)) + line((6, 9), (6, 15))
          + line((9, 9), (9, 15)) + parcel(7, 7, 1) + parcel(7, 3, 0, [0]) + parcel(3, 12, 0, [1])
          + parcel(12, 12, 0, [2]))

pipeline = {
    # one square parcel with one postcode
    "square": header() + rect(0, 0, 10, 10) + parcel(5, 5, 0, [0]),
    # a T-shaped road between three blocks, Steiner points every 1 m, Jones, closest
    "road_t_junction": header(steiner=7) + road_t,
    # the same, ppc_skeletonize with triangles, DeLucia-Black, shortest-edge branches
    "road_t_skeleton": header(b0=0x02 | 0x04 | 0x08 | 0x40, steiner=6) + road_t,
    # the same, cancelled at the third poll
    "road_t_cancel": header(cancel_at=3) + road_t,
    # duplicates, overlaps, a zero-length edge, crossings without vertex, a
    # parcel on a vertex, one outside, two in one face; run in both orders
    "degenerate_duplicates": header(b0=0x80, steiner=6, false2=6) + rect(0, 0, 10, 10) + rect(0, 0, 10, 10)
    + line((2, 0), (12, 0)) + [7, c(5), c(5)] + line((0, 5), (10, 5)) + line((0, 0), (10, 10))
    + [4 | (1 << 3), c(0), c(10), c(5), c(15), c(5), c(15), c(10), c(10)]
    + parcel(5, 5, 0, [0]) + parcel(2, 1, 2) + parcel(8, 3, 0, [0, 1]) + parcel(3, 7, 0) + parcel(14, 14, 0, [2])
    + parcel(1, 8, 3, [2, 3]) + parcel(5, 12, 1),
    # two-phase: a water face with an island, between two addressed strips
    "two_phase_water_island": header(b0=0x01, steiner=9) + rect(0, 0, 15, 15) + rect(5, 6, 10, 11)
    + line((0, 3), (15, 3)) + line((0, 13), (15, 13)) + parcel(2, 8, 2) + parcel(7, 8, 0, [0])
    + parcel(7, 1, 0, [1]) + parcel(7, 14, 0, [2]) + parcel(13, 8, 0),
    # ppc_faces with snap 1 m far from the origin: half-metre coordinates round
    "faces_snap_offset": header(b0=0x43, snap=6, offset=4) + rect(0, 0, 10.5, 10.5) + rect(0.5, 0.5, 5, 5)
    + line((5, 0.5), (5.5, 10.5)) + parcel(2, 2, 0, [0]) + parcel(8, 8, 0, [1]),
    # a 10 cm sliver road, a 1 mm notch, a parcel point 0.5 mm off a boundary
    "sliver_road": header(steiner=11, false2=5) + rect(0, 0, 12, 10) + line((0, 5), (12, 5))
    + line((0, 5.1), (12, 5.1)) + line((3, 0), (3, 0.001), (3.001, 0)) + parcel(6, 5.001, 1)
    + parcel(6, 2, 0, [0]) + parcel(6, 8, 0, [1]) + parcel(1, 0.0005, 3),
    # no skeleton: road faces are assigned whole
    "no_skeleton": header(b0=0x03) + road_t,
    # buildings: a 2 x 2 m footprint around each parcel point (the road's
    # reaches over its skeleton); run in both orders
    "buildings_road_t": header(b0=0x80, steiner=7, b3=0x40) + road_t,
    # infrastructure by shape, 'shape' (the road's code ignored) and 'both'
    # (the road too small for the shape rule: it stays a parcel by shape)
    "shape_road_t": header(b0=0x80, steiner=7, b3=0x20) + road_t,
    "shape_both_road_t": header(b0=0x80, steiner=7, b3=0x60) + road_t,
}

def f(v):
    """a fine coordinate: two bytes, 1/512 m"""
    n = int(round(v * 512)) & 0xFFFF
    return [n & 0xFF, n >> 8]


def fline(*ps):
    out = [(len(ps) - 2) << 3]
    for x, y in ps:
        out += f(x) + f(y)
    return out


def frect(x0, y0, x1, y1):
    return [3] + f(x0) + f(y0) + f(x1) + f(y1)


def fparcel(x, y, culture=0, codes=()):
    code_bits = 0
    for k, i in enumerate(codes):
        code_bits |= i << (2 * k)
    return [5] + f(x) + f(y) + [culture | (len(codes) << 2), code_bits]


# fine coordinates far from the origin block: two roads crossing at a shallow
# angle in a block, so that the crossings are rationals with large denominators
pipeline["fine_shallow_crossing"] = (
    [0x80, 4, 7 << 3, 1] + frect(-40, -30, 50, 30) + fline((-40, -3), (50, 2.3)) + fline((-40, 3), (50, 7.1))
    + fline((-40, -1.7), (50, 9.3)) + fline((-40, 4.1), (50, -6.3)) + fline((7, -30), (7.5, 30))
    + fparcel(-30, 0.2, 1) + fparcel(0, 20, 0, [0]) + fparcel(0, -20, 0, [1]) + fparcel(45, 25, 0, [2])
    + fparcel(45, -25, 2))

for name, data in pipeline.items():
    write("fuzz_pipeline", name, data)


# ---- fuzz_locator: the byte format of locator_inputs.h ----
def lring(*ps):
    """a kind-1 ring: points on the 16 x 16 grid (coordinate bytes)"""
    out = [len(ps)]
    for x, y in ps:
        out += [x, y]
    return out


def lrow(id_byte, p, *rings, op=0x04):
    """a kind-1 row; id_byte: 1 + (id_byte & 7) for op & 3 == 0, the
    negative-id code for 3, unused for 2 (INT32_MAX), four bytes for 1"""
    out = [op] + ([] if op & 3 == 2 else list(struct.pack("<i", id_byte)) if op & 3 == 1 else [id_byte]) + [p]
    for r in rings:
        out += r
    return out


SQ = lring((0, 0), (10, 0), (10, 10), (0, 10))
HOLE = lring((2, 2), (4, 2), (4, 4), (2, 4))
locator = {
    "square": [0, 0] + lrow(0, 0, SQ),
    # region 1 with a hole that region 2 fills, region 3 next to it (1/3 and 1 mm coordinates)
    "hole_and_neighbour": [0, 0] + lrow(0, 2, SQ, HOLE) + lrow(1, 0, HOLE)
    + lrow(2, 0, lring((10, 0), (15, 0), (15, 0xc8), (0x9a, 10))),
    # overlapping rows: INT32_MAX under a small id, a duplicate id, refused ids and a LINESTRING
    "overlaps_and_bad_ids": [1, 0] + lrow(0, 0, SQ, op=0x06) + lrow(4, 0, lring((5, 5), (15, 5), (15, 15), (5, 15)))
    + lrow(4, 0, lring((1, 1), (12, 3), (3, 12))) + lrow(0, 0, SQ, op=0x07) + lrow(-7, 0, HOLE, op=0x05)
    + [0x00, 0x00, 45] + list(hdr(2, SRID) + pts([(0, 0), (1, 1)])),
    # garbage bytes, raw doubles far away (kind 2, MULTIPOLYGON), unclosed rings
    "garbage_and_raw_doubles": [0, 0] + [0x00, 3, 5, 1, 2, 3, 4, 5]
    + [0x18, 1, 0, 4] + list(struct.pack("<8d", -1e300, -1e300, 1e300, -1e300, 1e300, 1e300, -1e300, 1.5e300))
    + lrow(2, 3, SQ, lring((1, 1), (9, 1), (9, 9)), lring((11, 0), (14, 0), (14, 3)), lring((12, 1), (13, 1), (13, 2)), op=0x24),
    # far from the origin (kScale/kShift 1 and 3) and a small memory ceiling
    "far_and_tiny_ceiling": [2, 40] + lrow(0, 0, SQ, op=0x44) + lrow(1, 0, SQ, op=0xc4),
    # issue 15's crash in small: a zig-zag ring between opposite corners of its box,
    # a square over it, points from the bytes (NaN, infinity, on the diagonal)
    "zigzag": [4, 3] + [0x0c, 0, 0xb7, 0x0b, 99, 99] + lrow(1, 0, lring((0, 0), (15, 0), (15, 15), (0, 15)), op=0x04)
    + list(struct.pack("<6d", math.nan, 1, math.inf, 50, 50, 50)),
}
for name, data in locator.items():
    write("fuzz_locator", name, data)
