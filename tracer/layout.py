"""Column numbers of the flat arrays that the compiled kernel reads and writes.

Plain integers (no numba here): :mod:`tracer.pack` fills the arrays, the kernel
reads them (numba freezes module-level ints as constants), and
:mod:`tracer.raytree` turns the recorded rows back into a ray tree.
"""

# obj_i: per object integers (materials need no index: mat has one row per object).
#   O_KIND is the shape's code: its index in tracer.shapes.SHAPES.
#   O_TRI_* and O_BVH_* say which rows of the triangle and node tables are the object's.
O_KIND, O_TRANSFORMED, O_TRI_START, O_TRI_COUNT, O_BVH_START, O_BVH_COUNT = range(6)
OBJ_INT_FIELDS = 6
# obj_f: per object shape numbers (object space), as each shape module's pack() lays them out.
OBJ_FLOAT_FIELDS = 8

# mat: per material.
M_COLOR, M_SPECULAR = 0, 3
M_KA, M_KD, M_KS, M_SHININESS, M_KR, M_KT, M_IOR = range(6, 13)
M_CHECKER, M_COLOR2, M_CHECKER_SIZE = 13, 14, 17
MAT_FIELDS = 18

# lights: position (0..2), intensity (3..5).
L_POSITION, L_INTENSITY = 0, 3
LIGHT_FIELDS = 6

# fp: float settings.
FP_WL, FP_WR, FP_WB, FP_WT = range(4)
FP_EYE_VCS = 4          # eu, ev, en
FP_EYE_WORLD = 7        # e M + r
FP_U, FP_V, FP_N = 10, 13, 16   # rows of M
FP_DU, FP_DV = 19, 20
FP_MIN_CONTRIBUTION = 21
FP_BACKGROUND = 22
FP_AMBIENT = 25
FP_OFFSET = 28          # self-intersection offset, relative to the hit's magnitude
FLOAT_FIELDS = 29

# ip: integer settings.
IP_WIDTH, IP_HEIGHT, IP_MAX_DEPTH, IP_SAMPLES, IP_GRID_K, IP_JITTER, IP_SEED = range(7)
INT_FIELDS = 7

#: Default self-intersection offset: a secondary ray starts this far off the
#: surface, times (max|P| + max|O| + t) of its hit, so it scales with the scene.
#: A float64 hit point is good to a few ulps (~1e-16) of those magnitudes; 1e-11
#: leaves a margin of ~1e5 ulps (enough under transforms of condition number
#: ~1e3) while moving secondary rays by an invisible 1e-11 of the scene's size.
OFFSET_SCALE = 1e-11
#: The same rule for the float32 kernel (tracer.float32), whose hit points are good to a
#: few units of its roundoff u = 6e-8: a mesh floor showed acne below 1e-6 (17 u) and none
#: from there on; 1e-5 leaves ten times that. It moves secondary rays by 1e-5 of the
#: scene's size, which the float32 image shows at contact shadows (docs/speed.md).
OFFSET_SCALE_SINGLE = 1e-5
#: The precisions the image kernel is built in; float64 is the model's.
PRECISIONS = ("float64", "float32")

# A ray waiting in the image kernel's batches (tracer.kernel.batch): origin (0..2),
# direction (3..5), weight, depth, kind, the object it cannot hit (the one it leaves,
# or -1), and its tree (which of the batch's primary rays it descends from).
R_WEIGHT, R_DEPTH, R_KIND, R_SKIP, R_TREE = range(6, 11)
RAY_FIELDS = 11

# Ray kinds (also the columns of the ray counts).
PRIMARY, REFLECTED, TRANSMITTED, SHADOW = range(4)
KIND_NAMES = ("primary", "reflected", "transmitted", "shadow")
# Why a ray spawned no child although its material asked for one.
STOP_NONE, STOP_MISS, STOP_DEPTH, STOP_CONTRIBUTION = range(4)
STOP_NAMES = (None, "miss", "depth", "contribution")

# Recorded ray-tree nodes (one row per ray).
N_PARENT, N_KIND, N_DEPTH, N_WEIGHT = range(4)
N_ORIGIN, N_DIRECTION = 4, 7
N_HIT, N_T, N_POINT, N_NORMAL = 10, 11, 12, 15
N_OBJECT, N_ENTERING = 18, 19
N_LOCAL = 20
N_TIR, N_STOP, N_SAMPLE = 23, 24, 25
N_KR, N_KT = 26, 27
N_OD, N_AMBIENT = 28, 31
N_SHADOW_FIRST, N_SHADOW_COUNT = 34, 35
N_PART = 36             # where on the object: its triangle, box face or cylinder part
NODE_FIELDS = 37

# Recorded shadow rays (one row per shadow ray).
S_NODE, S_LIGHT, S_DIRECTION, S_DISTANCE = 0, 1, 2, 5
S_TRANSMITTANCE, S_BLOCKER, S_BLOCK_T = 6, 7, 8
S_N_DOT_L, S_R_DOT_V, S_DIFFUSE, S_SPECULAR = 9, 10, 11, 14
SHADOW_FIELDS = 17

# rc: recording counters.
RC_NODES, RC_SHADOWS, RC_TRUNCATED = range(3)
