"""Writes the SYNTHETIC Ninapro-style example recordings of this folder with SciPy's MAT
writer: one compressed Level 5 MAT-file per subject (S1_E3_A1.mat, S2_E3_A1.mat) in the
Ninapro layout (glove N x 22 in degrees, restimulus, rerepetition, subject, exercise, emg),
and, for tests/recording_formats.rs, subject 1's file uncompressed (S1_E3_A1_v6.mat), as a
long-form CSV (S1_E3_A1.csv) and as long-form Parquet written by pyarrow (S1_E3_A1.parquet:
integer subject and trial, dictionary-coded objects, row groups of 100 rows). SciPy and
pyarrow are independent writers: the test reads these files with handsyn's own readers.
Run: python3 make.py (SciPy, NumPy and pyarrow needed; the outputs are committed)."""
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import scipy.io

rate = 100.0
grasps = {1: "large_diameter", 2: "small_diameter", 3: "medium_wrap", 4: "tripod", 5: "lateral"}
rest, length, k = 8, 20, 22
# a flexed hand in degrees, cyberglove-22's convention (flexion and spread positive, 0 = flat)
base = np.array([30, 20, 15, 10, 40, 50, 30, 45, 55, 35, 8, 45, 50, 30, 3, 40, 45, 30, 3, 10, 5, 2], float)
names = ["T_ROT", "T_MCP", "T_IP", "TI_ABD", "I_MCP", "I_PIP", "I_DIP", "M_MCP", "M_PIP", "M_DIP", "MI_ABD",
         "R_MCP", "R_PIP", "R_DIP", "RM_ABD", "L_MCP", "L_PIP", "L_DIP", "LR_ABD", "PALM_ARCH", "W_PITCH", "W_YAW"]

def subject(s, rng):
    glove, stim, rep = [], [], []
    def add_rest():
        glove.extend(base * 0.1 + rng.normal(0, 0.5, (rest, k)))
        stim.extend([0] * rest); rep.extend([0] * rest)
    add_rest()
    shapes = {g: base * (0.6 + 0.15 * g) + rng.normal(0, 4, k) for g in grasps}
    for r in (1, 2, 3):
        for g in grasps:
            posture = shapes[g] + rng.normal(0, 2, k)
            glove.extend(posture + rng.normal(0, 0.5, (length, k)))
            stim.extend([g] * length); rep.extend([r] * length)
            add_rest()
    glove = np.round(np.array(glove), 2)
    n = len(glove)
    cells = np.empty((1, 2), dtype=object); cells[0, 0] = "a"; cells[0, 1] = np.array([1.0, 2.0])
    return {"emg": np.round(rng.normal(0, 1, (n, 2)), 3), "glove": glove,
            "restimulus": np.array(stim, np.uint8).reshape(-1, 1),
            "rerepetition": np.array(rep, float).reshape(-1, 1),
            "subject": np.array([[float(s)]]), "exercise": np.array([[3.0]]),
            # non-numeric variables, as some files carry, for the test's error messages
            "info": "SYNTHETIC Ninapro-style example (handsyn)", "cells": cells, "meta": {"rate": rate},
            "cplx": np.array([[1 + 2j]])}

rng = np.random.default_rng(20261217)
for s in (1, 2):
    c = subject(s, rng)
    scipy.io.savemat(f"S{s}_E3_A1.mat", c, do_compression=True, format="5")
    if s == 1:
        scipy.io.savemat("S1_E3_A1_v6.mat", c, do_compression=False, format="5")
        keep = [i for i in range(len(c["glove"])) if c["restimulus"][i, 0] != 0]
        columns = {"subject": pa.array([1] * len(keep), pa.int64()),
                   "object": pa.array([grasps[int(c["restimulus"][i, 0])] for i in keep]).dictionary_encode(),
                   "trial": pa.array([int(c["rerepetition"][i, 0]) for i in keep], pa.int32()),
                   "time_s": pa.array([i / rate for i in keep], pa.float64())}
        for j, name in enumerate(names):
            columns[name] = pa.array([float(c["glove"][i, j]) for i in keep], pa.float64())
        pq.write_table(pa.table(columns), "S1_E3_A1.parquet", row_group_size=100)
        with open("S1_E3_A1.csv", "w") as f:
            f.write("subject,object,trial,time_s," + ",".join(names) + "\n")
            for i, row in enumerate(c["glove"]):
                label = int(c["restimulus"][i, 0])
                if label == 0:
                    continue
                f.write(f"1,{grasps[label]},{int(c['rerepetition'][i, 0])},{repr(i / rate)}," + ",".join(repr(float(v)) for v in row) + "\n")
