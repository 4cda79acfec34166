#!/usr/bin/python3
# Usage: tests/benchmarks/overlap_oracle.py CAMPAIGN_DIR [-o CSV] [--runs N] [--threshold-m 0.002]
#        tests/benchmarks/overlap_oracle.py --run RUN_H5 [--detail]      (one run, its deepest samples)
#        tests/benchmarks/overlap_oracle.py --self-test
"""An interpenetration oracle that reads only a run's OUTPUT: how deep, and how much, the living bodies of
each recorded sample overlap, from the poses in run.h5 and the collision solids rebuilt from the case text
the run file holds. It shares no code with the engine's geometry (engine/interpenetration.cpp,
engine/collision*.cpp): the solids are rebuilt here from the primitives' documented definitions
(docs/config.md; the ring phase and the sphere-cone cap rings as engine/primitives.cpp places them, so that
the solids are the same polyhedra), and the overlap is measured by a different method.

Geometry. Every component's COLLISION surface (`collision_segments` rings where given) is cut into convex
polyhedra with no approximation: box, cylinder, frustum, sphere (icosphere) and sphere-cone are convex
themselves; a hollow cylinder is its n wall sectors (each the convex hull of two outer and two inner ring
vertices at both ends); a hollow box is its 6 (5 when open) wall slabs. Each piece is held as the convex
hull of its vertices (scipy's qhull: face planes and edge directions); that every vertex is a hull vertex
is checked (the convexity of the piece).

Measures, per pair of convex pieces of two distinct living bodies (in the first body's axes):
- depth_m: the penetration depth, the least translation that separates the two pieces, by the separating
  axis theorem over every face normal of both and every cross product of an edge of one with an edge of
  the other (exact for convex polyhedra; edge-through-edge and face-through-face crossings with no vertex
  inside the other read their true depth, which the engine's vertex monitor reads as 0). A body pair's
  depth is the largest over its piece pairs: a lower bound of the translation that separates the bodies.
- volume_m3: the volume of the two pieces' intersection (qhull's half-space intersection), computed for
  piece pairs deeper than the contact skin (0.5 mm); a body pair's volume is the sum over its piece pairs,
  which over-counts where pieces of one body overlap each other (the EEB tanks lie inside the solid EEB
  frustum), so it is an upper bound.
- vertex_depth_m: what a vertex-only monitor sees, for comparison: the deepest vertex of one piece inside
  the other (its least distance to the piece's face planes).
- closest_gap_lb_m: for pieces that do not overlap, the largest separation along those axes: a lower
  bound of their distance (exact for face contact), showing how close the bodies came (resting contact
  holds them within the 0.5 mm skin), over the samples other than split instants (parts start flush).

Poses (docs/output.md, "Track segments"): a point p_V of the vehicle frame of a body holding a segment's
components is at r_BF_F + R(q_FB) (p_V - com) in ECEF. The centre of mass is computed here from the
components' FLOWN surfaces (`segments`, as the engine's mass properties are) and their mass_kg, density_kg_m3
or material density, and checked against the segment's recorded `com_in_vehicle_m`; every split is checked:
each child's first recorded position against its parent's pose carried to the child's centre of mass.

Samples: every recorded sample time (every 0.5 s and every event) at which two living bodies' bounding
spheres overlap. At an event time a track's last row before the event (a parent that split, or the
pre-split row of a track that keeps its name) is not a living body; rows with mass 0 (demised) are not.
Threshold: a body pair deeper than --threshold-m (default 2 mm, the engine's default
collision.max_interpenetration_m, 4 x the 0.5 mm skin) counts as an overlap; resting contact legitimately
reaches about the skin.

Limits: only what the run recorded is seen (samples every output.interval_s and events), not the steps
between them, as with the engine's monitor; `mesh` components are refused (primitives only); a body pair's
depth is per convex piece pair, so a piece straddling two pieces of the other body reads its depth in each
(a lower bound)."""
import argparse
import csv
import glob
import math
import os
import sys
import time
import tomllib

import h5py
import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection
from scipy.spatial import QhullError

SKIN_M = 5e-4
GAP_MARGIN_M = 2e-3  # piece pairs whose bounds come within this are tested (and give the gap)
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# ------------------------------------------------------------------------------------------------ pieces
class Piece:
    """A convex polyhedron: vertices, face planes n.x <= d (|n| = 1), unique edge directions."""

    def __init__(self, vertices, component=''):
        v = np.unique(np.round(np.asarray(vertices, float), 12), axis=0)
        hull = ConvexHull(v)
        # convex: every vertex on the hull's surface (a vertex strictly inside it would be a dent)
        slack = -hull.equations[:, 3][None, :] - v @ hull.equations[:, :3].T
        inside = int(np.sum(slack.min(axis=1) > 1e-9))
        if inside:
            raise ValueError(f'{component}: piece is not convex ({inside} vertices inside its hull)')
        self.component = component
        self.vertices = v
        self.volume = hull.volume
        # centroid of the hull: tetrahedra from an interior point
        c0 = v.mean(axis=0)
        tets = v[hull.simplices]  # [m,3,3]
        vols = np.abs(np.einsum('ij,ij->i', tets[:, 0] - c0, np.cross(tets[:, 1] - c0, tets[:, 2] - c0))) / 6
        self.centroid = (vols[:, None] * (tets.sum(axis=1) + c0) / 4).sum(axis=0) / vols.sum()
        n, d = hull.equations[:, :3], -hull.equations[:, 3]
        key = np.round(np.hstack([n, d[:, None]]), 9)
        _, first = np.unique(key, axis=0, return_index=True)
        self.normals, self.offsets = n[first], d[first]
        e = np.concatenate([v[hull.simplices[:, 1]] - v[hull.simplices[:, 0]],
                            v[hull.simplices[:, 2]] - v[hull.simplices[:, 1]],
                            v[hull.simplices[:, 0]] - v[hull.simplices[:, 2]]])
        self.edges = unique_directions(e)
        self.lo, self.hi = v.min(axis=0), v.max(axis=0)

    def moved(self, rotation, translation):
        """The piece under x -> rotation x + translation (a new object, same hull)."""
        p = object.__new__(Piece)
        p.component = self.component
        p.vertices = self.vertices @ rotation.T + translation
        p.volume = self.volume
        p.centroid = rotation @ self.centroid + translation
        p.normals = self.normals @ rotation.T
        p.offsets = self.offsets + p.normals @ translation
        p.edges = self.edges @ rotation.T
        p.lo, p.hi = p.vertices.min(axis=0), p.vertices.max(axis=0)
        return p


def unique_directions(e):
    length = np.linalg.norm(e, axis=1)
    e = e[length > 1e-12] / length[length > 1e-12, None]
    # canonical sign: the largest-magnitude component positive
    sign = np.sign(e[np.arange(len(e)), np.argmax(np.abs(e), axis=1)])
    e = e * sign[:, None]
    _, first = np.unique(np.round(e, 9), axis=0, return_index=True)
    return e[np.sort(first)]


def penetration_depth(a, b):
    """[m] Least translation separating convex pieces a and b (SAT, exact for polyhedra); <= 0: apart."""
    cross = np.cross(a.edges[:, None, :], b.edges[None, :, :]).reshape(-1, 3)
    length = np.linalg.norm(cross, axis=1)
    cross = cross[length > 1e-9] / length[length > 1e-9, None]
    axes = np.concatenate([a.normals, b.normals, cross])
    pa, pb = a.vertices @ axes.T, b.vertices @ axes.T
    overlap = np.minimum(pa.max(axis=0) - pb.min(axis=0), pb.max(axis=0) - pa.min(axis=0))
    return float(overlap.min())


def vertex_depth(solid, points):
    """[m] Deepest of `points` inside convex `solid` (least distance to its face planes), 0 if none."""
    slack = solid.offsets[None, :] - points @ solid.normals.T  # >= 0 inside
    inner = slack.min(axis=1)
    return float(max(inner.max(), 0.0))


def intersection_volume(a, b):
    """[m^3] Volume of the intersection of convex pieces a and b (qhull half-space intersection)."""
    normals = np.concatenate([a.normals, b.normals])
    offsets = np.concatenate([a.offsets, b.offsets])
    # Chebyshev centre: maximise r with n.x + r <= d
    res = linprog(np.array([0, 0, 0, -1.0]), A_ub=np.hstack([normals, np.ones((len(normals), 1))]),
                  b_ub=offsets, bounds=[(None, None)] * 3 + [(0, None)], method='highs')
    if res.status != 0 or res.x[3] < 1e-7:
        return 0.0
    try:
        hs = HalfspaceIntersection(np.hstack([normals, -offsets[:, None]]), res.x[:3])
        return float(ConvexHull(hs.intersections).volume)
    except QhullError:
        return float('nan')


# ------------------------------------------------------------------------------------------- primitives
def ring(x, r, n):
    k = np.arange(n)
    az = 2.0 * np.pi * k / n
    return np.column_stack([np.full(n, x), r * np.cos(az), r * np.sin(az)])


def revolve_points(profile, n):
    pts = []
    for x, r in profile:
        pts.append(np.array([[x, 0.0, 0.0]]) if r == 0.0 else ring(x, r, n))
    return np.concatenate(pts)


def icosphere(radius, subdivisions):
    g = 0.5 * (1.0 + math.sqrt(5.0))
    v = [np.array(p, float) for p in [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g),
                                      (0, -1, -g), (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]]
    v = [radius * p / np.linalg.norm(p) for p in v]
    tris = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
            (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
            (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                m = v[a] + v[b]
                v.append(radius * m / np.linalg.norm(m))
                mid[key] = len(v) - 1
            return mid[key]
        finer = []
        for a, b, c in tris:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            finer += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        tris = finer
    return np.array(v)


def shape_pieces(shape, collision):
    """Convex pieces (component axes) of a `shape` table; `collision` picks collision_segments."""
    kind = shape['type']
    n = shape.get('collision_segments', shape.get('segments')) if collision else shape.get('segments')
    if kind == 'box':
        s = 0.5 * np.array(shape['size_m'], float)
        return [np.array([[sx, sy, sz] for sx in (-s[0], s[0]) for sy in (-s[1], s[1]) for sz in (-s[2], s[2])])]
    if kind == 'hollow_box':
        half = 0.5 * np.array(shape['size_m'], float)
        w = float(shape['wall_thickness_m'])
        clo, chi = -half + w, half - w
        face = shape.get('open_face')
        if face:
            axis = 'xyz'.index(face[1])
            if face[0] == '+':
                chi[axis] = half[axis]
            else:
                clo[axis] = -half[axis]
        boxes = []  # outer minus cavity: x slabs full, y slabs within the cavity's x, z slabs within x and y
        lo, hi = -half.copy(), half.copy()
        for axis in range(3):
            for lower, upper in ((lo[axis], clo[axis]), (chi[axis], hi[axis])):
                if upper - lower <= 0.0:
                    continue
                b_lo, b_hi = lo.copy(), hi.copy()
                b_lo[axis], b_hi[axis] = lower, upper
                boxes.append(np.array([[x, y, z] for x in (b_lo[0], b_hi[0]) for y in (b_lo[1], b_hi[1])
                                       for z in (b_lo[2], b_hi[2])]))
            lo[axis], hi[axis] = clo[axis], chi[axis]
        return boxes
    if kind == 'cylinder':
        h = 0.5 * shape['length_m']
        return [revolve_points([(-h, shape['radius_m']), (h, shape['radius_m'])], n)]
    if kind == 'hollow_cylinder':
        h = 0.5 * shape['length_m']
        ro, ri = shape['outer_radius_m'], shape['inner_radius_m']
        o0, o1, i0, i1 = ring(-h, ro, n), ring(h, ro, n), ring(-h, ri, n), ring(h, ri, n)
        out = []
        for k in range(n):
            j = (k + 1) % n
            out.append(np.array([o0[k], o0[j], o1[k], o1[j], i0[k], i0[j], i1[k], i1[j]]))
        return out
    if kind == 'frustum':
        L = shape['length_m']
        return [revolve_points([(0.0, 0.0), (0.0, shape['radius_start_m']), (L, shape['radius_end_m']),
                                (L, 0.0)], n)]
    if kind == 'sphere':
        return [icosphere(shape['radius_m'], shape['subdivisions'])]
    if kind == 'sphere_cone':
        rn, rb = shape['nose_radius_m'], shape['base_radius_m']
        half = math.radians(shape['half_angle_deg'])
        cap_angle = 0.5 * math.pi - half
        step = 2.0 * math.pi / n
        cap_rings = max(1, math.ceil(cap_angle / step))
        profile = [(0.0, 0.0)]
        for k in range(1, cap_rings + 1):
            polar = cap_angle * k / cap_rings
            profile.append((rn * (1.0 - math.cos(polar)), rn * math.sin(polar)))
        tangent_r = rn * math.cos(half)
        base_x = rn * (1.0 - math.sin(half)) + (rb - tangent_r) / math.tan(half)
        if rb > tangent_r:
            profile.append((base_x, rb))
        profile.append((base_x, 0.0))
        return [revolve_points(profile, n)]
    raise ValueError(f'shape type {kind!r} not supported by the oracle')


def euler_321(roll_deg, pitch_deg, yaw_deg):
    r, p, y = (math.radians(a) for a in (roll_deg, pitch_deg, yaw_deg))
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def quat_matrix(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class Case:
    """The components of a case text: collision pieces (vehicle frame), mass and centre of mass."""

    def __init__(self, case_text, materials_path):
        case = tomllib.loads(case_text)
        with open(materials_path, 'rb') as f:
            materials = tomllib.load(f)
        self.components = {}
        for c in case['component']:
            if 'shape' not in c:
                raise ValueError(f"component {c['name']}: mesh files are not supported by the oracle")
            rot = euler_321(*c.get('orientation_deg', [0.0, 0.0, 0.0]))
            pos = np.array(c.get('position_m', [0.0, 0.0, 0.0]), float)
            flown = [Piece(p @ rot.T + pos, c['name']) for p in shape_pieces(c['shape'], False)]
            volume = sum(p.volume for p in flown)
            centroid = sum(p.volume * p.centroid for p in flown) / volume
            if 'mass_kg' in c:
                mass = c['mass_kg']
            else:
                mass = c.get('density_kg_m3', materials[c['material']]['density_kg_m3']) * volume
            pieces = [Piece(p @ rot.T + pos, c['name']) for p in shape_pieces(c['shape'], True)]
            self.components[c['name']] = dict(mass=mass, com=centroid, pieces=pieces)

    def body(self, names):
        """(centre of mass in the vehicle frame, pieces in body axes about it, bounding radius)."""
        mass = sum(self.components[n]['mass'] for n in names)
        com = sum(self.components[n]['mass'] * self.components[n]['com'] for n in names) / mass
        pieces = [p.moved(np.eye(3), -com) for n in names for p in self.components[n]['pieces']]
        radius = max(np.linalg.norm(p.vertices, axis=1).max() for p in pieces)
        return com, pieces, radius


# ------------------------------------------------------------------------------------------- body pairs
def pair_overlap(pieces_a, pieces_b, rot_ab, trans_ab, volumes=True):
    """Overlap of two bodies, b placed in a's axes by x_a = rot_ab x_b + trans_ab. Returns a dict."""
    moved = [p.moved(rot_ab, trans_ab) for p in pieces_b]
    lo_a = np.array([p.lo for p in pieces_a]); hi_a = np.array([p.hi for p in pieces_a])
    lo_b = np.array([p.lo for p in moved]); hi_b = np.array([p.hi for p in moved])
    m = GAP_MARGIN_M
    near = np.all((lo_a[:, None, :] <= hi_b[None, :, :] + m) & (lo_b[None, :, :] <= hi_a[:, None, :] + m), axis=2)
    out = dict(depth=0.0, volume=0.0, vertex_depth=0.0, comp_a='', comp_b='', piece_pairs=0, gap=math.inf)
    for i, j in zip(*np.nonzero(near)):
        a, b = pieces_a[i], moved[j]
        out['piece_pairs'] += 1
        depth = penetration_depth(a, b)
        out['gap'] = min(out['gap'], max(-depth, 0.0))
        if depth <= 0.0:
            continue
        vd = max(vertex_depth(a, b.vertices), vertex_depth(b, a.vertices))
        out['vertex_depth'] = max(out['vertex_depth'], vd)
        if depth > out['depth']:
            out.update(depth=depth, comp_a=a.component, comp_b=b.component)
        if volumes and depth > SKIN_M:
            out['volume'] += intersection_volume(a, b)
    return out


# --------------------------------------------------------------------------------------------- run file
def s(x):
    return x.decode() if isinstance(x, bytes) else str(x)


class Track:
    def __init__(self, name, g, case):
        self.name = name
        self.t = g['t_s'][:]
        self.r = g['r_BF_F_m'][:]
        self.q = g['q_FB_wxyz'][:]
        self.mass = g['mass_kg'][:]
        seg = g['segments']
        self.seg_start = seg['t_start_s'][:]
        self.seg_com_recorded = seg['com_in_vehicle_m'][:]
        self.seg_components = [s(c).splitlines() for c in seg['components'][:]]
        self.seg_body = [case.body(c) for c in self.seg_components]
        # row -> segment: segment j from the LAST row at its start time (the post-split row of a duplicate)
        self.seg_of_row = np.zeros(len(self.t), int)
        for j in range(1, len(self.seg_start)):
            start = np.nonzero(self.t <= self.seg_start[j] + 1e-12)[0][-1]
            self.seg_of_row[start:] = j
        self.row_at = {}
        for i, t in enumerate(self.t):
            self.row_at[float(t)] = i  # the last row at that time

    def first_row_at(self, t):
        return int(np.nonzero(self.t == t)[0][0])


def check_run(path, materials, threshold_m, detail=False):
    t0 = time.time()
    with h5py.File(path, 'r') as f:
        case = Case(s(f.attrs['case_text']), materials)
        tracks = {name: Track(name, f['bodies'][name], case) for name in f['bodies']}
        ev = {k: f['events'][k][:] for k in ('t_s', 'kind', 'body', 'detail')}
        attrs = {k: f.attrs[k] for k in f.attrs if k != 'case_text'}
    # 1. centres of mass against the recorded segments
    com_err = max(float(np.abs(tr.seg_body[j][0] - tr.seg_com_recorded[j]).max())
                  for tr in tracks.values() for j in range(len(tr.seg_start)))
    # 2. every split: each child's first position = parent pose carried to the child's centre of mass
    ended = set()  # (track, time) of a parent's last row at its fragmentation
    split_times = {float(t) for t, kind in zip(ev['t_s'], ev['kind']) if s(kind) == 'fragmentation'}
    split_err = 0.0
    for t, kind, detail_text in zip(ev['t_s'], ev['kind'], ev['detail']):
        if s(kind) != 'fragmentation':
            continue
        for clause in s(detail_text).split(': ', 1)[1].split('; '):
            parent, children = clause.split(' -> ')
            children = children.split(', ')
            pt = tracks[parent]
            prow = pt.first_row_at(t)
            if parent not in children:
                ended.add((parent, float(t)))
            pcom = pt.seg_body[pt.seg_of_row[prow]][0]
            R = quat_matrix(pt.q[prow])
            for child in children:
                ct = tracks[child]
                crow = ct.row_at[float(t)]
                ccom = ct.seg_body[ct.seg_of_row[crow]][0]
                expect = pt.r[prow] + R @ (ccom - pcom)
                split_err = max(split_err, float(np.abs(ct.r[crow] - expect).max()),
                                float(np.abs(quat_matrix(ct.q[crow]) - R).max()))
    # 3. every sample time with two living bodies
    times = sorted({float(t) for tr in tracks.values() for t in tr.t})
    best = dict(depth=0.0, volume=0.0, vertex_depth=0.0, pair='', comps='', t=float('nan'))
    max_volume = (0.0, '', float('nan'))
    max_vertex = 0.0
    closest_gap = math.inf
    n_times = n_checks = n_over = 0
    rows = []
    for t in times:
        living = []
        for tr in tracks.values():
            i = tr.row_at.get(t)
            if i is None or (tr.name, t) in ended or not tr.mass[i] > 0.0:
                continue
            com, pieces, radius = tr.seg_body[tr.seg_of_row[i]]
            living.append((tr.name, tr.r[i], quat_matrix(tr.q[i]), pieces, radius))
        if len(living) < 2:
            continue
        n_times += 1
        for ia in range(len(living)):
            for ib in range(ia + 1, len(living)):
                na, ra, Ra, pa, rada = living[ia]
                nb, rb, Rb, pb, radb = living[ib]
                if np.linalg.norm(rb - ra) > rada + radb + 1e-3:
                    continue
                n_checks += 1
                o = pair_overlap(pa, pb, Ra.T @ Rb, Ra.T @ (rb - ra))
                if o['depth'] > threshold_m:
                    n_over += 1
                max_vertex = max(max_vertex, o['vertex_depth'])
                if t not in split_times:  # at a split the parts start flush (gap 0) by design
                    closest_gap = min(closest_gap, o['gap'])
                if o['volume'] > max_volume[0]:
                    max_volume = (o['volume'], f'{na}|{nb}', t)
                if o['depth'] > best['depth']:
                    best = dict(depth=o['depth'], volume=o['volume'], vertex_depth=o['vertex_depth'],
                                pair=f'{na}|{nb}', comps=f"{o['comp_a']}|{o['comp_b']}", t=t)
                if detail and o['depth'] > SKIN_M:
                    rows.append((t, na, nb, o))
    if detail:
        for t, na, nb, o in rows:
            print(f"  t={t:.6f} {na} | {nb}: depth {o['depth'] * 1e3:.3f} mm ({o['comp_a']} | {o['comp_b']}), "
                  f"volume {o['volume'] * 1e6:.3f} cm^3, vertex depth {o['vertex_depth'] * 1e3:.3f} mm")
    return dict(
        run=int(attrs.get('run_id', -1)), status=s(attrs['status']), sample_times=n_times, pair_checks=n_checks,
        pairs_over_threshold=n_over, deepest_depth_m=best['depth'], deepest_pair=best['pair'],
        deepest_components=best['comps'], deepest_t_s=best['t'], deepest_volume_m3=best['volume'],
        deepest_vertex_depth_m=best['vertex_depth'], max_volume_m3=max_volume[0], max_volume_pair=max_volume[1],
        max_volume_t_s=max_volume[2], max_vertex_depth_m=max_vertex, closest_gap_lb_m=closest_gap,
        engine_max_interpenetration_m=float(attrs['max_interpenetration_m']),
        engine_deepest_pair=f"{s(attrs['deepest_interpenetration_body_inside'])}|"
                            f"{s(attrs['deepest_interpenetration_body_solid'])}",
        engine_deepest_t_s=float(attrs['deepest_interpenetration_t_s']),
        engine_max_penetration_m=float(attrs['max_penetration_m']),
        com_check_m=com_err, split_check=split_err, seconds=time.time() - t0)


FIELDS = ['run', 'status', 'sample_times', 'pair_checks', 'pairs_over_threshold', 'deepest_depth_m',
          'deepest_pair', 'deepest_components', 'deepest_t_s', 'deepest_volume_m3', 'deepest_vertex_depth_m',
          'max_volume_m3', 'max_volume_pair', 'max_volume_t_s', 'max_vertex_depth_m', 'closest_gap_lb_m',
          'engine_max_interpenetration_m', 'engine_deepest_pair', 'engine_deepest_t_s',
          'engine_max_penetration_m', 'com_check_m', 'split_check', 'seconds']


# -------------------------------------------------------------------------------------------- self-test
def sampled_volume(a, b, n=2_000_000, seed=1):
    """Monte Carlo volume of a n b: uniform points in the two boxes' common bounds, inside both."""
    lo, hi = np.maximum(a.lo, b.lo), np.minimum(a.hi, b.hi)
    if np.any(hi <= lo):
        return 0.0, 0.0
    p = np.random.default_rng(seed).uniform(lo, hi, size=(n, 3))
    inside = np.all(p @ a.normals.T <= a.offsets, axis=1) & np.all(p @ b.normals.T <= b.offsets, axis=1)
    box = float(np.prod(hi - lo))
    frac = inside.mean()
    return box * frac, box * math.sqrt(frac * (1 - frac) / n)


def self_test():
    ok = True

    def report(name, got, want, tol):
        nonlocal ok
        good = abs(got - want) <= tol
        ok &= good
        print(f"{'ok  ' if good else 'FAIL'} {name}: {got:.6g} (expected {want:.6g} +- {tol:.2g})")

    unit = shape_pieces({'type': 'box', 'size_m': [1, 1, 1]}, True)[0]
    box_a = Piece(unit, 'a')
    # 1. two unit boxes overlapping by a 0.3 m slab
    b = box_a.moved(np.eye(3), np.array([0.7, 0, 0]))
    o = pair_overlap([box_a], [box_a], np.eye(3), np.array([0.7, 0, 0]))
    report('slab overlap: depth [m]', o['depth'], 0.3, 1e-12)
    report('slab overlap: volume [m^3]', o['volume'], 0.3, 1e-9)
    v, e = sampled_volume(box_a, b)
    report('slab overlap: sampled volume [m^3]', v, 0.3, 4 * e + 1e-12)
    # the overlapping corners lie on the other box's side faces: a vertex monitor reads 0 here too
    report('slab overlap: vertex depth [m]', o['vertex_depth'], 0.0, 0.0)
    # 2. edge through edge: a turned 45 deg about z (edge along z at x = a), b turned 45 deg about y (edge
    # along y at x = c - a), c = 2a - delta: no vertex of either inside the other; the overlap is
    # {|y| + |z| <= delta, a - delta + |z| <= x <= a - |y|}: depth delta along x, volume 2 delta^3 / 3.
    delta, a = 0.1, math.sqrt(0.5)
    rz, ry = euler_321(0, 0, 45), euler_321(0, 45, 0)
    pa = [box_a.moved(rz, np.zeros(3))]
    pb = [box_a.moved(ry, np.zeros(3))]
    c = np.array([2 * a - delta, 0, 0])
    o = pair_overlap(pa, pb, np.eye(3), c)
    report('edge through edge: vertex depth [m] (a vertex monitor reads 0)', o['vertex_depth'], 0.0, 0.0)
    report('edge through edge: depth [m]', o['depth'], delta, 1e-12)
    report('edge through edge: volume [m^3]', o['volume'], 2 * delta ** 3 / 3, 1e-12)
    v, e = sampled_volume(pa[0], pb[0].moved(np.eye(3), c))
    report('edge through edge: sampled volume [m^3]', v, 2 * delta ** 3 / 3, 4 * e)
    # 3. separated: 0.5 m gap
    o = pair_overlap([box_a], [box_a], np.eye(3), np.array([1.5, 0, 0]))
    report('separated: depth [m]', o['depth'], 0.0, 0.0)
    report('separated: volume [m^3]', o['volume'], 0.0, 0.0)
    # 4. a 0.3 m box in the cavity of a hollow cylinder (outer 1.0 m, inner 0.8 m, 16 sides, 2 m long):
    # its solid is the wall, not the cavity
    hollow = {'type': 'hollow_cylinder', 'outer_radius_m': 1.0, 'inner_radius_m': 0.8, 'length_m': 2.0,
              'segments': 48, 'collision_segments': 16}
    wall = [Piece(p, 'wall') for p in shape_pieces(hollow, True)]
    n = 16
    want = 0.5 * n * math.sin(2 * math.pi / n) * (1.0 - 0.64) * 2.0
    report('hollow cylinder: volume of its 16 sectors [m^3]', sum(p.volume for p in wall), want, 1e-9)
    small = [Piece(0.3 * unit, 'box')]
    o = pair_overlap(wall, small, np.eye(3), np.zeros(3))
    report('box in the cavity: depth [m]', o['depth'], 0.0, 0.0)
    report('box in the cavity: volume [m^3]', o['volume'], 0.0, 0.0)
    # the same box pushed 0.05 m into the wall at the +y vertex (inner vertex at y = 0.8): its face at
    # y = 0.85 lies 0.05 m beyond the inner vertex and the box straddles two sectors
    o = pair_overlap(wall, small, np.eye(3), np.array([0, 0.7, 0]))
    print(f"     box 0.05 m into the wall: depth {o['depth']:.4f} m, volume {o['volume'] * 1e6:.1f} cm^3, "
          f"vertex depth {o['vertex_depth']:.4f} m")
    ok &= o['depth'] > 0.04
    # 5. a thin wall crossed by a box with no vertex inside the wall, nor the wall's inside the box
    plate = [Piece(shape_pieces({'type': 'box', 'size_m': [0.02, 4, 4]}, True)[0], 'plate')]
    o = pair_overlap(plate, [box_a], np.eye(3), np.zeros(3))
    report('box through a 2 cm wall: vertex depth [m]', o['vertex_depth'], 0.0, 0.0)
    # the least translation that frees the box from the wall: half the box and half the wall
    report('box through a 2 cm wall: depth [m]', o['depth'], 0.51, 1e-12)
    report('box through a 2 cm wall: volume [m^3]', o['volume'], 0.02, 1e-12)
    # 6. the ATV-3 case's own solids at their design positions (configs/atv3/nominal.toml)
    case = Case(open(os.path.join(REPO, 'configs', 'atv3', 'nominal.toml')).read(),
                os.path.join(REPO, 'configs', 'materials.toml'))
    bay = [n for n in case.components if n.startswith(('epm_walls', 'epm_rack', 'eeb_', 'avionics'))]
    com_bay, bay_pieces, _ = case.body(bay)
    com_cap, cap_pieces, _ = case.body(['docking_system', 'epm_cap_front_cone', 'epm_cap_rear_cone'])
    com_rebr, rebr_pieces, _ = case.body(['rebr'])
    for push, want in ((0.0, 0.0), (0.005, 0.005)):
        o = pair_overlap(bay_pieces, cap_pieces, np.eye(3), com_cap - com_bay + np.array([push, 0, 0]))
        report(f'ATV-3: cap pushed {push * 1e3:g} mm along +x into the equipped bay: depth [m]', o['depth'], want,
               1e-12)
    # the REBR's base ring (radius 0.15 m at z = -0.98 m) stands 20 mm above rack 3's face at z = -1.15 m
    for push, want, gap in ((0.019, 0.0, 0.001), (0.025, 0.005, 0.0)):
        o = pair_overlap(bay_pieces, rebr_pieces, np.eye(3), com_rebr - com_bay + np.array([0, 0, -push]))
        report(f'ATV-3: REBR moved {push * 1e3:g} mm along -z towards rack 3: depth [m]', o['depth'], want, 1e-12)
        report(f'ATV-3: REBR moved {push * 1e3:g} mm along -z towards rack 3: gap lower bound [m]', o['gap'], gap,
               1e-9)
    print('self-test', 'passed' if ok else 'FAILED')
    return ok


# ------------------------------------------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('campaign', nargs='?', help='campaign directory (DIR/runs/run_NNNNNN.h5)')
    ap.add_argument('-o', '--output', help='CSV to write (default: stdout)')
    ap.add_argument('--runs', type=int, help='only the first N runs')
    ap.add_argument('--run', help='one run file')
    ap.add_argument('--detail', action='store_true', help='with --run: every pair sample deeper than the skin')
    ap.add_argument('--threshold-m', type=float, default=2e-3)
    ap.add_argument('--materials', default=os.path.join(REPO, 'configs', 'materials.toml'))
    ap.add_argument('--self-test', action='store_true', help='closed-form cases, then the ATV-3 design geometry')
    args = ap.parse_args()
    if args.self_test:
        sys.exit(0 if self_test() else 1)
    paths = [args.run] if args.run else sorted(glob.glob(os.path.join(args.campaign, 'runs', 'run_*.h5')))
    if args.runs:
        paths = paths[:args.runs]
    out = open(args.output, 'w', newline='') if args.output else sys.stdout
    w = csv.DictWriter(out, FIELDS, lineterminator='\n')
    w.writeheader()
    start = time.time()
    results = []
    for p in paths:
        r = check_run(p, args.materials, args.threshold_m, args.detail)
        results.append(r)
        w.writerow({k: (f'{v:.6g}' if isinstance(v, float) else v) for k, v in r.items()})
        out.flush()
        print(f"run {r['run']}: deepest {r['deepest_depth_m'] * 1e3:.3f} mm {r['deepest_pair']} at "
              f"{r['deepest_t_s']:.2f} s; engine {r['engine_max_interpenetration_m'] * 1e3:.3f} mm; "
              f"{r['pair_checks']} checks, {r['seconds']:.1f} s", file=sys.stderr)
    over = [r for r in results if r['deepest_depth_m'] > args.threshold_m]
    print(f'{len(results)} runs, {len(over)} deeper than {args.threshold_m * 1e3:g} mm, deepest '
          f"{max((r['deepest_depth_m'] for r in results), default=0) * 1e3:.3f} mm; "
          f"{time.time() - start:.0f} s", file=sys.stderr)


if __name__ == '__main__':
    main()
