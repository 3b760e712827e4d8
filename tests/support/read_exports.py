#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Reads `dustgrow export` files with independent readers (ASE for extended
XYZ, meshio for legacy VTK and XDMF) and compares positions and radii with
the HDF5 source, read by h5py. Prints one line per problem, exits 1 if any.

    read_exports.py SOURCE.h5 GROUP FILE.xyz FILE.vtk FILE.xdmf FRAMES.xyz FRAMES.xdmf TRAJ_GROUP
"""
import os
import sys
import xml.etree.ElementTree as ET

import ase.io
import h5py
import meshio
import numpy as np

source, group, xyz, vtk, xdmf, frames_xyz, frames_xdmf, trajectory = sys.argv[1:9]
problems = []


def compare(what, positions, radii, want_positions, want_radii):
    if positions.shape != want_positions.shape:
        problems.append(f"{what}: {positions.shape} positions, the source has "
                        f"{want_positions.shape}")
        return
    scale = np.max(np.abs(want_positions))
    if np.max(np.abs(positions - want_positions)) > 1e-15 * scale:
        problems.append(f"{what}: positions differ by {np.max(np.abs(positions - want_positions))}")
    if np.max(np.abs(np.ravel(radii) - want_radii)) > 1e-15 * np.max(want_radii):
        problems.append(f"{what}: radii differ")


with h5py.File(source, "r") as f:
    want_x = f[group + "/positions_cm"][()]
    want_r = f[group + "/radii_cm"][()]
    frames = sorted(f[trajectory].keys())
    frame_data = [(f[f"{trajectory}/{k}/positions_cm"][()], f[f"{trajectory}/{k}/radii_cm"][()])
                  for k in frames]

atoms = ase.io.read(xyz, format="extxyz")
compare("extended XYZ (ASE)", atoms.positions, atoms.arrays["radius"], want_x, want_r)
mesh = meshio.read(vtk)
compare("legacy VTK (meshio)", mesh.points, mesh.point_data["radius_cm"], want_x, want_r)
if mesh.cells[0].type != "vertex" or len(mesh.cells[0].data) != len(want_r):
    problems.append("legacy VTK: not one vertex cell per monomer")
mesh = meshio.read(xdmf)
compare("XDMF (meshio)", mesh.points, mesh.point_data["radius_cm"], want_x, want_r)

sequence = ase.io.read(frames_xyz, index=":", format="extxyz")
if len(sequence) != len(frame_data):
    problems.append(f"trajectory XYZ: {len(sequence)} frames, the source has {len(frame_data)}")
for k, (atoms, (x, r)) in enumerate(zip(sequence, frame_data)):
    compare(f"trajectory XYZ frame {k}", atoms.positions, atoms.arrays["radius"], x, r)

# The temporal XDMF collection: meshio reads one grid per file, so each grid
# is written out as its own XDMF document and read by meshio.
root = ET.parse(frames_xdmf).getroot()
collection = root.find("Domain/Grid")
grids = [g for g in collection if g.tag == "Grid"]
if collection.get("CollectionType") != "Temporal" or len(grids) != len(frame_data):
    problems.append(f"trajectory XDMF: {len(grids)} grids in a "
                    f"{collection.get('CollectionType')} collection, expected {len(frame_data)}")
folder = os.path.dirname(os.path.abspath(frames_xdmf))
for k, (grid, (x, r)) in enumerate(zip(grids, frame_data)):
    time = grid.find("Time")  # meshio's single-grid reader knows no <Time>
    if time is None or time.get("Value") != frames[k].split("_")[-1].lstrip("0"):
        problems.append(f"trajectory XDMF frame {k}: Time is not its collision")
    else:
        grid.remove(time)
    single = ET.Element("Xdmf", Version="3.0")
    ET.SubElement(single, "Domain").append(grid)
    one = os.path.join(folder, f"frame_{k}.xdmf")
    ET.ElementTree(single).write(one)
    mesh = meshio.read(one)
    compare(f"trajectory XDMF frame {k} (meshio)", mesh.points, mesh.point_data["radius_cm"], x, r)

for text in problems:
    print(text)
sys.exit(1 if problems else 0)
