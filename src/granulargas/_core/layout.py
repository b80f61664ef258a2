"""Column and slot numbers of the engine's packed arrays.

The engine keeps per-particle data in two row-major tables, so that everything about one disk
sits in one or two cache lines: ``pf`` (N, PF_COLS) float64 and ``pi`` (N, PI_COLS) int32. Scalar
parameters travel in ``fpar``/``ipar``, running sums in ``acc`` and counters in ``cnt``.
"""

# pf: per-particle floats, one 64-byte row per disk; the first five columns are all that a
# neighbour scan reads, so a neighbour costs one cache line.
PF_X = 0  # position, valid at the disk's local time
PF_Y = 1
PF_VX = 2
PF_VY = 3
PF_TLOC = 4  # local time at which the position is valid
PF_CAND_T = 5  # best predicted pair-collision time
PF_CROSS_T = 6  # next cell-crossing time
PF_WALL_T = 7  # next wall-hit time (circle)
PF_COLS = 8

# pi: per-particle integers (int32: counters only ever compared for equality, so wrapping
# after 2**32 velocity changes would be harmless)
PI_COUNT = 0  # velocity-change counter; a prediction made against an older value is stale
PI_CELL = 1
PI_NEXT = 2  # doubly linked cell list
PI_PREV = 3
PI_CAND_P = 4  # partner of the best pair candidate (-1 none)
PI_CAND_C = 5  # partner's counter when the candidate was predicted
PI_CROSS = 6  # crossing code: 0 = +x, 1 = -x, 2 = +y, 3 = -y, -1 none
PI_SPECIES = 7  # species index (row of the species table ``spec``); 0 for one species
PI_COLS = 8  # two 32-byte rows per cache line

# sf: the cell-sorted copy of the disks that the prediction after a uniform-heating step
# scans (``sort_f``, (N, SF_COLS) float64, see events.predict_all_before). Its integer companion
# ``sort_i`` holds, one after the other, the first slot of each cell (ncells + 1), a fill cursor
# per cell (ncells + 1), the disk in each slot (N) and each slot's best partner slot (N).
SF_X = 0
SF_Y = 1
SF_VX = 2
SF_VY = 3
SF_CAND_T = 4  # best pair-collision time found so far
SF_R = 5  # radius (mixtures)
SF_COLS = 6

# fpar: float parameters
F_BOX = 0  # periodic: side L; circle: container radius R
F_RADIUS = 1
F_CELL_W = 2
F_ORIGIN = 3  # coordinate of the cell grid's lower-left corner
F_ETA = 4
F_TC = 5
F_HEAT_DT = 6
F_KICK = 7  # std of a uniform-heating kick per component
F_WALL_KICK = 8  # scale of the inward wall kick
F_SAMPLE_DT = 9
F_RING_IN2 = 10  # squared inner/outer radius of the sampling ring
F_RING_OUT2 = 11
F_HIST_LO = 12
F_HIST_INVW = 13
F_PROF_DR = 14  # radial-profile bin width
F_STALL_RATIO = 15
F_THRESHOLD = 16  # restitution 'threshold': slower normal approaches are elastic; 0 off
# -- box, walls per side, gravity (H3: 28-45) --
F_BOX_Y = 28  # extent along y: the box's H; periodic: L (= F_BOX), circle: R
F_CELL_WY = 29  # cell height (F_CELL_W is the width)
F_ORIGIN_Y = 30  # y of the grid's lower edge (F_ORIGIN is its x)
F_GX = 31  # gravity (acceleration of every disk)
F_GY = 32
F_WALL_ETA = 33  # restitution of the 'inelastic' sides
F_SIDE_SCALE = 34  # 34-37: velocity scale of side s's rule (kick scale, sqrt(T_w))
F_VIB_AMP = 38  # vibrating sides: amplitude, angular frequency, phase
F_VIB_OMEGA = 39
F_VIB_PHASE = 40
F_BAND_LO = 41  # velocity sampling band along the profile axis (box)
F_BAND_HI = 42
F_PROF_INVW = 43  # 1 / profile bin width along the profile axis (box)
F_VIB_RISE = 44  # vibrating sides, triangle wave: fraction of the period spent rising
# -- speed (issue 12): 46-47 --
F_INV_M = 46  # 1 / I_M, so that a cell's column and row come without an integer division
F_SKIN = 47  # how far a disk may stray past its cell's faces before it changes cell (see cells)
# particles (mixtures, rough disks): slots 17-23
F_MTOT = 17  # total mass (n for one species of unit mass): the c.o.m. frame of the energy
F_BETA = 18  # tangential restitution of pair collisions (rough disks; -1 smooth)
F_WALL_BETA = 19  # tangential restitution at the circle's wall (-1 smooth)
# restitution / mean-field (H2): 24-27
F_DELTA = 24  # restitution 'viscoelastic': delta of eps(delta g_n^(1/5)); 0 off
F_VTAB = 25  # restitution 'viscoelastic': index in fpar where the eps table starts
F_ETA_SP = 26  # eta_species: index in fpar of the S x S restitution matrix (row-major)
# Every helper's slot range is covered (box, H3: 28-45) so that merges do not collide. With
# restitution='viscoelastic', fpar[fpar[F_VTAB]:] holds the eps table of _core.restitution
# (TABLE_LEN floats), appended after every other entry of fpar (species radii included).
# With eta_species the S x S matrix follows the species radii (before any table).
F_COLS = 48
#: fpar has F_COLS + S entries: F_SPECIES_R + s holds the radius of species s (mixtures), so
#: that the predictions need no species table of their own
F_SPECIES_R = F_COLS

# ipar: integer parameters
I_GEOM = 0  # 0 periodic, 1 circle
I_M = 1  # cells per side
I_HEAT = 2  # 0 none, 1 uniform (all disks), 2 uniform (random subset of I_HEAT_K disks)
I_HEAT_K = 3
I_WALL_KICK = 4  # 0 elastic wall; inward kick 1 half-normal, 2 fixed, 3 exponential; 4 thermal
I_SAMPLING = 5  # 1 while velocity sampling is on
I_RING = 6  # 1: sample only the ring; 0: every disk
I_STALL_BLOCK = 7  # events per stall-detection block
I_TRACE = 8  # 1: record pair and wall events in the trace buffer
# -- box, walls per side, gravity (H3: 16-29) --
I_PER_X = 16  # 1: the x axis is periodic (periodic geometry: both; circle: neither)
I_PER_Y = 17
I_MY = 18  # cells along y (I_M: cells along x)
I_GRAV = 19  # 1: gravity on (parabolic flights)
I_SIDE = 20  # 20-23: kind of side s (SIDE_*), s = 0 left, 1 right, 2 bottom, 3 top
I_SIDE_KICK = 24  # kick sides: the kick distribution (1 half-normal, 2 fixed, 3 exponential)
I_PROF_AXIS = 25  # box profiles along 0 = x, 1 = y
I_BAND = 26  # 1: velocity sampling only in the band F_BAND_LO < z <= F_BAND_HI (box)
I_VIB_WAVE = 27  # vibrating sides' waveform: 0 sine, 1 triangle (_core.vibration.WAVE_*)
I_VIB = 28  # 1: the box has a vibrating side (its wall time is re-predicted after a crossing)
# particles: slots 9-13
I_MIXTURE = 9  # 1: per-disk radius and mass from the species table (more than one species)
I_ROUGH = 10  # 1: rough pair collisions (beta > -1) change the angular velocities
I_ROUGH_WALL = 11  # 1: rough wall (wall_beta > -1)
I_KICK_MOMENTUM = 12  # uniform heating of a mixture: 0 equal velocity kicks, 1 equal momentum
# restitution (H2: 14-15)
I_ETA_SPECIES = 14  # 1: a pair's eta from the matrix at fpar[F_ETA_SP] (mixtures only)
I_COLS = 32

GEOM_PERIODIC = 0
GEOM_CIRCLE = 1
GEOM_BOX = 2

# the sides of the box, in the order of I_SIDE, F_SIDE_SCALE, A_SIDE_INJ, C_SIDE_HITS
SIDE_LEFT = 0
SIDE_RIGHT = 1
SIDE_BOTTOM = 2
SIDE_TOP = 3
# side kinds (I_SIDE + s)
SIDE_PERIODIC = -1
SIDE_ELASTIC = 0
SIDE_INELASTIC = 1
SIDE_THERMAL = 2
SIDE_KICK = 3
SIDE_VIBRATING = 4

# acc: running float sums and clocks
A_TIME = 0  # global simulated time
A_KE = 1  # kinetic energy (lab frame), updated incrementally
A_PX = 2  # total momentum, updated incrementally
A_PY = 3
A_KE_INT = 4  # time integral of the c.o.m.-frame kinetic energy since A_MEAS_T0
A_T_KE = 5  # time up to which A_KE_INT is integrated
A_MEAS_T0 = 6  # start of the measurement window
A_DISSIPATED = 7  # energy lost in collisions
A_INJECTED = 8  # energy given by kicks (uniform and wall)
A_VIRIAL = 9  # sum over collisions of r_ij . (momentum given to i), for the pressure
A_WALL_IMPULSE = 10  # sum of |normal momentum change| at the wall
A_HEAT_NEXT = 11  # time of the next uniform-heating step
A_SAMPLE_NEXT = 12  # time of the next sampling instant
A_BLOCK_T0 = 13  # stall detection: time at the start of the current block
A_BLOCK_EMA = 14  # stall detection: moving average of block durations
# -- box, walls per side, gravity (H3: 20-37) --
A_GX = 20  # copies of gravity for the helpers that see only acc (integrate_energy)
A_GY = 21
A_SIDE_INJ = 22  # 22-25: energy given by side s (negative: taken)
A_SIDE_IMP = 26  # 26-29: |normal momentum| given by side s (its pressure)
# particles: slots 15-19
A_ROT = 15  # rotational kinetic energy sum I w^2 / 2, updated incrementally
A_ROT_INT = 16  # time integral of A_ROT since A_MEAS_T0
A_T_ROT = 17  # time up to which A_ROT_INT is integrated
A_COLS = 40

# cnt: int64 counters
C_EVENTS = 0  # processed particle events (all kinds, stale ones included)
C_COLLISIONS = 1
C_WALL = 2
C_CROSSINGS = 3
C_TC = 4
C_STALE = 5
C_KICKS = 6  # heatings given (uniform kicks and wall kicks)
C_HEAT_STEPS = 7
C_SAMPLES = 8  # sampling instants
C_BLOCK_EVENTS = 9
C_TRACE = 10  # entries written to the trace buffer
# -- box, walls per side, gravity (H3: 15-29) --
C_SIDE_HITS = 15  # 15-18: hits on side s
C_COLS = 32

# kernel exit status
S_TIME = 0  # reached t_stop
S_COLLISIONS = 1  # reached the collision target
S_BUDGET = 2  # event budget of this call used up
S_TRACE_FULL = 3
S_STALL = 4
S_SERIES_FULL = 5  # the series buffer of this call is full, or the point waited for taken
S_NONE = -1  # returned by an event handler to the loop: carry on

# series: a run's series points, taken by the event loop at fixed collision counts (one row
# each; ``series`` (K, SR_COLS) float64, see engine.series_point)
SR_TIME = 0
SR_COLLISIONS = 1
SR_KE = 2  # translational kinetic energy, c.o.m. frame
SR_CLUSTER = 3  # fraction of the disks with at least SC_KMIN neighbours within ST_CUT
SR_POTENTIAL = 4  # potential energy in the field (the box; 0 elsewhere)
SR_COLS = 5
# sctl (int64): the series' control
SC_NEXT = 0  # collision count of the next point; -1: no points in this call
SC_EVERY = 1  # collisions between points
SC_CAP = 2  # rows of ``series`` this call may fill
SC_ROWS = 3  # rows filled
SC_KMIN = 4  # neighbours that make a disk part of a cluster
SC_COLS = 5
# sctf (float64): the cluster measure's geometry and where the call stops
ST_CUT = 0  # neighbour distance
ST_LENGTH = 1  # periodic side L, circle radius R, box width W
ST_HEIGHT = 2  # box height H
ST_SAMPLES = 3  # stop at the first point with at least this many velocity samples (inf: none)
# stop at the first point with t - ST_T0 >= ST_ELAPSED (inf: none): the caller's own
# subtraction, so that the loop stops exactly where the caller's test would
ST_T0 = 4
ST_ELAPSED = 5
ST_COLS = 6

# spec: the species table, one row per species
SP_RADIUS = 0
SP_MASS = 1
SP_INERTIA = 2  # moment of inertia kappa m r^2
SP_COLS = 4

# sp_mom: per-species sums over the sampling instants (c.o.m.-frame velocities)
SM_COUNT = 0  # velocities sampled
SM_V2 = 1  # sum |v|^2
SM_V4 = 2  # sum |v|^4
SM_IW2 = 3  # sum I w^2
SM_COLS = 4

KIND_PAIR = 0
KIND_WALL = 1
