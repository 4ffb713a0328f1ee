"""The small scenes that tests/mpi_identity.py runs on 1-6 ranks and
perf/refactor_identity.py runs before and after a refactor: between them every
medium representation, the sponge and the PML, a free surface, periodic axes,
point and moment sources, receivers and receiver lines, plane and volume
snapshots."""
import os

COMMON = """
[[source]]
type = "force"
position = [{sx}, {sy}, {sz}]
direction = [0.3, -0.5, 0.8]
amplitude = 1.0e9
wavelet = "ricker"
f0 = 40.0
[[source]]
type = "moment"
position = [{mx}, {my}, {mz}]
moment = [1.0, -0.5, -0.5, 0.2, 0.0, 0.3]
amplitude = 1.0e9
wavelet = "ricker"
f0 = 30.0
t0 = 0.01
[[receiver]]
name = "middle"
position = [{rx}, {ry}, {rz}]
[[receiver_line]]
name = "line"
from = [42.5, 41.25, 45.0]
to = [{lx}, 145.0, 105.0]
count = 9
[snapshots]
times = [0.02, 0.04]
planes = ["xy", "xz", "yz"]
through = [{rx}, {ry}, {rz}]
fields = ["ux", "uz", "vx"]
volume = true
[output]
folder = "{out}"
prefix = "{prefix}"
energy_every = 7
"""

# (name, scene body); every grid splits into 2, 3 and 4 boxes.
SCENES = {
    # Uniform isotropic medium (the stencil kernel), sponge layers on all faces.
    "homogeneous": """
[grid]
spacing = 10.0
points = [24, 20, 16]
[time]
duration = 0.05
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1700.0
rho = 2400.0
[boundary]
thickness = 4
""",
    # The thrust-fold model, scaled Igel tensor, with a free surface on top.
    "thrust_fold": """
[grid]
spacing = 10.0
points = [24, 20, 16]
[time]
duration = 0.05
[model]
generate = "thrust_fold"
mode = "scale"
vp_range = [2100.0, 6000.0]
base = { type = "igel1995", vp = 3000.0, rho = 2000.0, order = "paper" }
[boundary]
free_surface = true
absorbing = ["x-", "x+", "y-", "y+", "z+"]
thickness = 4
""",
    # Two layers (an indexed medium), periodic in x and y (wrapping across ranks).
    "periodic": """
[grid]
spacing = 10.0
points = [24, 20, 16]
periodic = [true, true, false]
[time]
duration = 0.05
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1700.0
rho = 2400.0
[[medium]]
type = "vti"
vp0 = 3500.0
vs0 = 1900.0
rho = 2500.0
epsilon = 0.1
delta = 0.05
gamma = 0.08
tilt = 30.0
region = "layer"
z_top = 80.0
z_bottom = 1.0e9
[boundary]
absorbing = ["z-", "z+"]
thickness = 4
""",
}


# The PML under a free surface: its passes read a window wider than the
# halo, and its layers on y and z+ cross the boxes' faces.
SCENES["pml"] = SCENES["homogeneous"].replace("thickness = 4", """absorber = "pml"
free_surface = true
absorbing = ["x-", "x+", "y-", "y+", "z+"]
thickness = 4""")
# The checkpoint test below writes these two every 60 and 20 steps, set for
# their runs at 0.5 dt_max (88 and 29 steps): their time step stays pinned
# there (the planned 0.9 takes 49 and 16). The other two run at the planned dt.
for name in ("thrust_fold", "pml"):
    SCENES[name] = SCENES[name].replace("duration = 0.05", "duration = 0.05\ndt_fraction = 0.5")


def scene_file(tmp, name, prefix, extra=""):
    body = SCENES[name] + COMMON.format(
        sx=115.0, sy=97.5, sz=72.5, mx=80.0, my=100.0, mz=85.0, rx=118.75, ry=101.25,
        rz=77.5, lx=185.0, out=tmp, prefix=prefix) + extra
    path = os.path.join(tmp, f"{prefix}.toml")
    with open(path, "w") as f:
        f.write(body)
    return path


