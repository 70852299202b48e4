#!/usr/bin/python3
"""Render a quad or triangle mesh (OBJ/OFF) to a PNG for quick looks: flat shading, face
edges, painter's algorithm, orthographic views. Quads whose smallest corner scaled Jacobian is
<= 0 are drawn red, < 0.3 orange. Usage: render-mesh.py MESH OUT.png [--view az,el] [--size N]
Uses numpy and Pillow (Debian python3-numpy, python3-pil); development aid, not a test."""
import argparse, math
import numpy as np
from PIL import Image, ImageDraw

def read(path):
    V, F = [], []
    text = open(path).read()
    if path.endswith('.off'):
        t = text.split()
        nv, nf = int(t[1]), int(t[2]); i = 4
        V = [list(map(float, t[i + 3 * k:i + 3 * k + 3])) for k in range(nv)]; i += 3 * nv
        for _ in range(nf):
            n = int(t[i]); F.append([int(x) for x in t[i + 1:i + 1 + n]]); i += n + 1
    else:
        for line in text.splitlines():
            s = line.split()
            if not s: continue
            if s[0] == 'v': V.append([float(x) for x in s[1:4]])
            elif s[0] == 'f': F.append([int(x.split('/')[0]) - 1 for x in s[1:]])
    return np.array(V), F

def min_sj(P):
    n = np.zeros(3)
    k = len(P)
    for i in range(k):
        c = np.cross(P[(i + 1) % k] - P[i], P[i - 1] - P[i]); l = np.linalg.norm(c)
        if l > 0: n += c / l
    if np.linalg.norm(n) == 0: return -1
    n /= np.linalg.norm(n)
    best = 1
    for i in range(k):
        a, b = P[(i + 1) % k] - P[i], P[i - 1] - P[i]
        d = np.linalg.norm(a) * np.linalg.norm(b)
        best = min(best, np.dot(np.cross(a, b), n) / d if d > 0 else 0)
    return best

ap = argparse.ArgumentParser()
ap.add_argument('mesh'); ap.add_argument('out')
ap.add_argument('--view', default='30,20'); ap.add_argument('--focus', default=''); ap.add_argument('--radius', type=float, default=0.1); ap.add_argument('--size', type=int, default=900)
a = ap.parse_args()
V, F = read(a.mesh)
if a.focus:
    c = np.array([float(x) for x in a.focus.split(',')])
    F = [f for f in F if np.linalg.norm(V[f].mean(0) - c) < a.radius]
    used = sorted({v for f in F for v in f})
az, el = [math.radians(float(x)) for x in a.view.split(',')]
R1 = np.array([[math.cos(az), 0, math.sin(az)], [0, 1, 0], [-math.sin(az), 0, math.cos(az)]])
R2 = np.array([[1, 0, 0], [0, math.cos(el), -math.sin(el)], [0, math.sin(el), math.cos(el)]])
W = (V - (V[used].mean(0) if a.focus else V.mean(0))) @ R1.T @ R2.T
U = W[used] if a.focus else W
scale = 0.9 * a.size / max(U[:, 0].ptp(), U[:, 1].ptp())
img = Image.new('RGB', (a.size, a.size), (255, 255, 255)); dr = ImageDraw.Draw(img)
light = np.array([0.3, 0.5, 1.0]); light /= np.linalg.norm(light)
order = sorted(range(len(F)), key=lambda f: W[F[f], 2].mean())
for f in order:
    P = W[F[f]]
    n = np.cross(P[1] - P[0], P[2] - P[0]); ln = np.linalg.norm(n)
    if ln == 0: continue
    n /= ln
    shade = 0.35 + 0.65 * abs(np.dot(n, light))
    sj = min_sj(V[F[f]]) if len(F[f]) == 4 else 1
    base = (230, 40, 40) if sj <= 0 else (240, 160, 60) if sj < 0.3 else (150, 180, 230)
    col = tuple(int(c * shade) for c in base)
    pts = [(a.size / 2 + scale * p[0], a.size / 2 - scale * p[1]) for p in P]
    dr.polygon(pts, fill=col, outline=(30, 30, 40))
img.save(a.out)
