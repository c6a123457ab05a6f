#!/usr/bin/env python3
"""Cross-check of gfmd-relax --thickness against ContactMechanics' finite-thickness half-space.

A development aid, not a test (it needs numpy and ContactMechanics, which the project's tests
do not): the kernel gfmd-relax applied, G(q) = ũ(q)/p̃(q) from the pressure and the sheet
position it writes, against 1/K(q) of ContactMechanics' PeriodicFFTElasticHalfSpace with the
same thickness and Poisson's ratio (its `young` is Young's modulus E = E'(1 − ν²)).

usage: scripts/layer-crosscheck.py RUN/ THICKNESS POISSON [MODULUS]
where RUN/ holds pressure.npy and displacement.npy of
  gfmd-relax surf.npy --pressure P --thickness T --poisson NU --fields displacement -o RUN/
"""
import sys

import numpy as np
from ContactMechanics import PeriodicFFTElasticHalfSpace

run, thickness, poisson = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
modulus = float(sys.argv[4]) if len(sys.argv) > 4 else 8.0 / 3.0
p = np.load(f"{run}/pressure.npy")
z = np.load(f"{run}/displacement.npy")
ny, nx = p.shape
pt, zt = np.fft.fft2(p), np.fft.fft2(z)
mine = zt / np.where(pt == 0, 1, pt)
solid = PeriodicFFTElasticHalfSpace(
    (nx, ny), modulus * (1 - poisson**2), physical_sizes=(nx, ny), thickness=thickness, poisson=poisson
)
k = np.asarray(solid.surface_stiffness)
qx = 2 * np.pi * np.fft.fftfreq(nx)
qy = 2 * np.pi * np.fft.fftfreq(ny)
q = np.hypot(qx[None, :], qy[:, None])
# The stiffness ContactMechanics holds is a half spectrum; the kernel is even, so it is K(|q|)
# on the grid's modes: match them by |q| through its own layout.
kq = np.zeros_like(q)
half = np.asarray(k)
if half.shape == (nx // 2 + 1, ny):
    half = half.T
for iy in range(ny):
    for ix in range(nx):
        jx = ix if ix <= nx // 2 else nx - ix
        jy = iy if ix <= nx // 2 else (ny - iy) % ny
        kq[iy, ix] = half[jy, jx].real
mask = (q > 0) & (np.abs(pt) > 1e-8 * np.abs(pt).max())
rel = np.abs(mine[mask].real * kq[mask] - 1)
print(f"modes compared: {mask.sum()} of {q.size - 1}; max |G_gfmd K_CM - 1| = {rel.max():.2e}")
