"""The two loading stages of a biaxial test, driven from Python between short LAMMPS runs.

**Packing** (friction 0): all four walls are servo-controlled (:mod:`gsmtools.dem.servo`)
until the stress on every wall is within ``stress_tolerance`` of the confining stress and
the sample is in equilibrium: the unbalanced-force ratio (mean over bodies of the magnitude
of the net contact force, over the mean contact force; body-level, as the analysis defines it:
:func:`gsmtools.analysis.run.unbalanced_force_ratio`) is below ``unbalanced_force_ratio``.
Opposite walls move together on their mean stress; they settle apart only while the sample
is out of equilibrium (a net force on it), so checking each wall costs little more time.

**Shearing** (friction ``mu``): the bottom and top walls approach each other at a constant
speed ``strain_rate * H0 / 2`` each (``H0`` the height at the start of shearing), the two
lateral walls are servo-controlled to the confining stress, until the axial strain
``(H0 - H) / H0`` reaches ``final_axial_strain``. The lateral servo runs inside LAMMPS at
every step, each wall on its own stress, and adds an integral term to the proportional one:
the walls must keep moving as the sample dilates, and a purely proportional servo holds
them only with a standing stress error.

Both record the walls every servo interval and a full frame (bodies and contacts) at
fixed strain intervals (shearing) or at the start and end (packing), and hand every interval
to the driver (``after_interval``: its guards, checkpoints and stop on SIGTERM), with
whether a checkpoint is due and the loop's own state, from which an interrupted stage
resumes. A finished shearing stage reports its quasi-static evidence
(:mod:`gsmtools.analysis.quasistatic`) in its summary.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

from gsmtools.analysis.frames import Frame
from gsmtools.analysis.quasistatic import quasi_static_evidence
from gsmtools.analysis.run import frame_balance
from gsmtools.dem.servo import LATERAL_INTEGRAL, OUTWARD, AdaptiveServo, lateral_gains, wall_stresses
from gsmtools.dem.simulation import Simulation, StageError
from gsmtools.dem.state import AssemblyState

log = logging.getLogger("gsmtools")

SERVO_INTERVAL_STEPS = 100  # timesteps between two servo updates (packing; the most in shearing)
MIN_SERVO_INTERVAL_STEPS = 10  # fewest timesteps between two servo updates in shearing
STRAIN_PER_INTERVAL = 2e-4  # shearing: most axial strain between two servo updates (at 5 /s and the
# gravel's timestep, 100 steps were 0.2 % strain, and the lateral stress swung to 7 times the target)
AXIAL_RAMP_STRAIN = 0.005  # shearing: the axial walls reach their speed over this strain (no start shock)
LATERAL_SPEED_LIMIT = 2.0  # shearing: the lateral servo's speed scale, in units of the axial walls' speed (in a box
# half as wide as high, a sample dilating at 37 deg, widening 4x as fast as it shortens, moves each lateral wall at
# twice the axial walls' speed). The packing servo's limit (a wall's travel per interval, 5 m/s at I = 4e-3 with
# 10-step intervals) let a wall losing contact chatter: SC0B blew up at 2 % strain (discs at 25 m/s with local
# damping, 167 m/s with dashpots); at this limit it shears on.
EQUILIBRIUM_CHECK_INTERVALS = 10  # servo intervals between two equilibrium checks in packing
PACK_CHECKPOINT_INTERVALS = 200  # servo intervals between two packing checkpoints
WALL_TRAVEL_PER_INTERVAL = 0.05  # most a wall moves in one interval, in diameters of the smallest body
FAST_APPROACH_SPEEDUP = 10.0  # packing: walls close in this much faster while the sample is far from jammed
FAST_APPROACH_STRESS = 0.1  # ... and while every wall stress is below this fraction of the target
APPROACH_DAMPING_RATIO = 0.3  # packing: contact dashpots (fraction of critical) until every wall holds the target
FRAME_TABLES = ("bodies", "contacts", "wall_contacts")
HISTORY_FIELDS = ("time", "step", "axial_strain", "walls", "wall_force", "wall_stress", "wall_contacts", "max_speed")


@dataclass(frozen=True, kw_only=True)
class StageParams:
    """What both stages need, in SI units (written by the workflow as JSON): the contact law, the
    damping, the confining stress and the integration. :class:`PackParams` and
    :class:`ShearParams` add each stage's own; :meth:`from_json` reads either."""

    stage: str
    kn_particle_N_m: float
    kn_wall_N_m: float
    kn_ks_ratio: float
    friction: float
    wall_friction: float
    local_damping: float
    contact_damping_ratio: float
    confining_stress_Pa: float
    timestep_s: float
    max_steps: int
    fines_mass_scale: float = 1.0  # factor on the mass and inertia of sand bodies (dem.*_fines_mass_scaling)
    local_damping_affine: float = 0.0  # 1: local damping relative to the walls' affine field (dem.local_damping_frame)
    local_damping_conserves_momentum: float = 0.0  # 1: its net force taken back (dem.local_damping_conserves_momentum)

    STAGE: ClassVar[str] = ""

    def __post_init__(self) -> None:
        if self.stage != self.STAGE:
            raise ValueError(f"{type(self).__name__} is for stage {self.STAGE!r}, got {self.stage!r}")
        for name, value in asdict(self).items():
            if name == "stage":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise ValueError(f"stage parameter {name} must be a finite number, got {value!r}")
            if value < 0:
                raise ValueError(f"stage parameter {name} must not be negative, got {value!r}")

    @staticmethod
    def from_dict(data: dict[str, Any]) -> PackParams | ShearParams:
        """The parameters of the stage ``data["stage"]`` names ("pack" or "shear"), checked."""
        kinds = {k.STAGE: k for k in (PackParams, ShearParams)}
        kind = kinds.get(data.get("stage"))
        if kind is None:
            raise ValueError(f"stage must be 'pack' or 'shear', got {data.get('stage')!r}")
        unknown = set(data) - set(kind.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown {kind.STAGE} parameters {sorted(unknown)}")
        return kind(**data)

    @staticmethod
    def from_json(text: str) -> PackParams | ShearParams:
        return StageParams.from_dict(json.loads(text))

    def digest(self) -> str:
        """Hash of the parameters: a checkpoint made with other parameters is not resumed."""
        return hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True, kw_only=True)
class PackParams(StageParams):
    """Packing: every wall servo-controlled to the confining stress until equilibrium."""

    stress_tolerance: float  # every wall within this fraction of the target
    unbalanced_force_ratio: float  # ... and the sample's unbalanced-force ratio below this
    solid_area_m2: float  # total solid area of the bodies, m^2
    fast_approach_solid_fraction: float  # the walls close in fast until this solid fraction

    STAGE: ClassVar[str] = "pack"


@dataclass(frozen=True, kw_only=True)
class ShearParams(StageParams):
    """Shearing: the axial walls approach at a constant strain rate, the lateral walls hold the stress."""

    axial_strain_rate_per_s: float
    final_axial_strain: float
    output_strain_interval: float  # a frame every this much axial strain
    checkpoint_strain_interval: float  # a checkpoint every this much axial strain
    inertial_number: float  # I of the loading rate for the coarse size

    STAGE: ClassVar[str] = "shear"


class Recorder:
    """Wall history and frames of a stage (history on every rank, frames on rank 0).

    ``body_class[b - 1]`` is the class ("coarse" or "sand") of body ``b``.
    """

    def __init__(self, body_class: np.ndarray, history: dict[str, list] | None = None,
                 frames: list[dict] | None = None, count: int = 0) -> None:
        self.body_class = np.asarray(body_class)
        self.history = history or {k: [] for k in HISTORY_FIELDS}
        self.frames = frames or []
        self.count = count  # frames taken so far, known on every rank (control flow must agree)

    def record(self, sim: Simulation, strain: float, forces: np.ndarray, contacts: np.ndarray) -> None:
        walls = sim.walls()
        row = (sim.time, sim.step, strain, walls, forces, wall_stresses(forces, walls), contacts, sim.max_speed())
        for key, value in zip(HISTORY_FIELDS, row):
            self.history[key].append(np.asarray(value, dtype=np.float64))

    def frame(self, sim: Simulation, strain: float, mu: float) -> dict[str, Any] | None:
        """Gather a full frame: bodies and contacts (returned on rank 0)."""
        state = sim.snapshot()
        contacts = sim.contacts()
        walls = sim.wall_contacts()
        self.count += 1
        if sim.rank != 0:
            return None
        limit = mu * contacts["fn"] * (1.0 - 1e-9)  # a dashpot can make fn tensile: its Coulomb limit is 0, no slip
        contacts["sliding"] = (np.linalg.norm(contacts["ft"], axis=1) >= limit) & (contacts["fn"] > 0) & (mu > 0)
        frame = {"strain": strain, "time": state.time, "walls": np.asarray(state.walls),
                 "bodies": frame_bodies(state, self.body_class), "contacts": contacts, "wall_contacts": walls}
        self.frames.append(frame)
        return frame


def frame_bodies(state: AssemblyState, body_class: np.ndarray) -> dict[str, np.ndarray]:
    """Per-body table of a state, sorted by body id: rigid bodies, then lone discs merged in.

    A lone disc keeps angle 0 (LAMMPS does not track it; its rotation does not change its shape).
    """
    a, b = state.atoms, state.bodies
    lone = np.flatnonzero(a["atom_type"] == 2)
    ids = np.concatenate([b["body_id"], a["atom_body"][lone]]).astype(np.int64)
    order = np.argsort(ids)
    table = {
        "id": ids,
        "x": np.concatenate([b["com_x"], a["x"][lone]]), "y": np.concatenate([b["com_y"], a["y"][lone]]),
        "angle": np.concatenate([b["angle"], np.zeros(len(lone))]),
        "vx": np.concatenate([b["vx"], a["vx"][lone]]), "vy": np.concatenate([b["vy"], a["vy"][lone]]),
        "omega": np.concatenate([b["omega"], a["omega"][lone]]),
        "mass": np.concatenate([b["mass"], a["mass"][lone]]),
    }
    table = {k: v[order] for k, v in table.items()}
    table["class"] = np.asarray(body_class)[table["id"] - 1]
    return table


def frame_balance_of(recorder: Recorder, frame: dict[str, Any], mu: float) -> dict[str, float]:
    """Contact vs wall stress and the unbalanced-force ratio of a frame of ``recorder`` (rank 0), as
    the analysis computes them (:func:`gsmtools.analysis.run.frame_balance`): one definition of each."""
    record = Frame(index=0, axial_strain=frame["strain"], time=frame["time"], walls=np.asarray(frame["walls"]),
                   bodies=frame["bodies"], contacts=frame["contacts"], wall_contacts=frame["wall_contacts"])
    return frame_balance(record, mu)


def current_balance(sim: Simulation, recorder: Recorder, mu: float) -> dict[str, float] | None:
    """:func:`frame_balance_of` the state now (collective; the figures on rank 0, None elsewhere)."""
    state, contacts, walls = sim.snapshot(), sim.contacts(), sim.wall_contacts()
    if sim.rank != 0:
        return None
    frame = {"strain": 0.0, "time": state.time, "walls": np.asarray(state.walls),
             "bodies": frame_bodies(state, recorder.body_class), "contacts": contacts, "wall_contacts": walls}
    return frame_balance_of(recorder, frame, mu)


def smallest_body_radius(state: AssemblyState, among: np.ndarray | None = None) -> float:
    """Radius of the largest disc of the smallest body, m: lone discs and rigid bodies alike.

    The wall speeds are set from it, not from the smallest disc (a clump's small corner
    discs, down to a tenth of its size, do not make it any easier to overlap). ``among``
    (bodies,) bool by body id - 1: the smallest of those bodies only.
    """
    a = state.atoms
    largest = np.zeros(int(a["atom_body"].max()) + 1)
    np.maximum.at(largest, a["atom_body"].astype(np.int64), a["radius"])
    ids = np.unique(a["atom_body"].astype(np.int64))
    if among is not None:
        ids = ids[np.asarray(among)[ids - 1]]
    return float(largest[ids].min())


def servo_interval_steps(params: StageParams) -> int:
    """Timesteps between two servo updates: 100 in packing; in shearing as many as keep the axial
    strain between updates within ``STRAIN_PER_INTERVAL``: a multiple of 10, from 10 to 100."""
    if params.stage == "pack" or params.axial_strain_rate_per_s == 0:
        return SERVO_INTERVAL_STEPS
    steps = STRAIN_PER_INTERVAL / (params.axial_strain_rate_per_s * params.timestep_s)
    # the wall-force mean samples every tenth
    tens = np.floor(steps / MIN_SERVO_INTERVAL_STEPS) * MIN_SERVO_INTERVAL_STEPS
    return int(np.clip(tens, MIN_SERVO_INTERVAL_STEPS, SERVO_INTERVAL_STEPS))


def _max_wall_speed(state: AssemblyState, params: StageParams) -> float:
    tau = servo_interval_steps(params) * params.timestep_s
    return WALL_TRAVEL_PER_INTERVAL * 2.0 * smallest_body_radius(state) / tau


def _progress(stage: str, sim: Simulation, strain: float, stresses: np.ndarray, started: float,
              extra: str = "") -> None:
    if sim.rank == 0:
        s = " ".join(f"{v / 1e3:7.1f}" for v in stresses)
        log.info("%s step %8d strain %.4f wall stress kPa [%s] %s(%.0f s)", stage, sim.step, strain, s, extra,
                 time.perf_counter() - started)


AfterInterval = Callable[[Recorder, dict, bool], None]
"""``after_interval(recorder, loop, due)``: called once every servo interval; ``loop`` is the stage
loop's state to resume from (JSON-able), ``due`` whether the stage's schedule asks for a checkpoint."""


def pack(sim: Simulation, state: AssemblyState, params: PackParams, recorder: Recorder,
         after_interval: AfterInterval, resumed: Mapping | None = None) -> dict[str, float]:
    """Servo all walls to the confining stress until equilibrium; return the final figures.

    While the solid fraction is below ``params.fast_approach_solid_fraction`` and no wall
    carries more than ``FAST_APPROACH_STRESS`` of the target, the walls close in
    ``FAST_APPROACH_SPEEDUP`` times faster than the servo's top speed: in a loose sample
    they only sweep up sparse bodies (a wall hit at that speed overlaps a disc by about 1 %
    of the smallest diameter), and the approach is most of the travel.

    Until every wall holds the target within ``stress_tolerance`` (the sample is jammed: a
    loose one reaches that on no four walls at once), the bodies are damped by contact dashpots of
    ``APPROACH_DAMPING_RATIO`` of critical (or the stage's own, if stronger) instead of local
    damping; from there on the stage's own damping alone acts (the paper's: local damping,
    no dashpots), and it alone brings the sample to equilibrium: the unbalanced-force ratio
    is checked only then, and while every wall is within the tolerance the walls hold still
    (a servo correcting each interval's noise kept a settling sample creeping: the ratio near
    2e-3 at 86,000 steps in SC20C; with the walls still it fell below 1e-4 within 30,000
    steps from the same state). Local damping opposes each body's velocity in the lab frame, so it
    resists the bulk motion of a sample swept together by moving walls. Measured on the
    demo's SC20C (6,068 bodies) with local damping throughout: the walls read 0.3-3 MPa in
    bursts at a solid fraction of 0.5 (walls at the fast speed), 100-250 kPa from 0.74 to
    0.87 over 100,000 steps at the servo's top speed, and after reaching the target the
    sample crept on (rearrangements) with the unbalanced-force ratio near 2e-3 at 86,000
    steps. With dashpots until the target is held, then local damping alone: equilibrium
    (ratio 6.6e-4) in 50,100 steps, as dashpots alone (53,100).

    ``resumed``: the loop state of a checkpoint (its damping phase, its servo's learnt
    stiffness, its interval count), where a resumed stage goes on from.
    """
    target, tau = params.confining_stress_Pa, SERVO_INTERVAL_STEPS * params.timestep_s
    v_max = _max_wall_speed(state, params)
    if recorder.count == 0:
        recorder.frame(sim, 0.0, params.friction)
    started, cycle, ratio = time.perf_counter(), 0, float("inf")
    forces, _ = sim.wall_forces()
    stresses = wall_stresses(forces, sim.walls())
    approaching = not np.all(np.abs(stresses / target - 1.0) <= params.stress_tolerance)
    own_from = sim.step
    servo = AdaptiveServo(params.kn_wall_N_m, params.kn_particle_N_m, params.stress_tolerance / 4)
    if resumed:
        cycle, ratio, approaching, own_from = (resumed[k] for k in ("cycle", "ratio", "approaching", "own_from"))
        servo.restore(resumed["servo"])
    if approaching:
        sim.set_damping(0.0, max(params.contact_damping_ratio, APPROACH_DAMPING_RATIO))
    while True:
        forces, contacts = sim.wall_forces()
        walls = sim.walls()
        stresses = wall_stresses(forces, walls)
        fraction = params.solid_area_m2 / ((walls[1] - walls[0]) * (walls[3] - walls[2]))
        loose = fraction < params.fast_approach_solid_fraction
        fast = loose and stresses.max() < FAST_APPROACH_STRESS * target
        within = bool(np.all(np.abs(stresses / target - 1.0) <= params.stress_tolerance))  # every wall
        if approaching and within:
            sim.set_damping(params.local_damping, params.contact_damping_ratio)  # held: the stage's own damping
            approaching, own_from = False, sim.step
        if within and not approaching and cycle % EQUILIBRIUM_CHECK_INTERVALS == 0:
            balance = current_balance(sim, recorder, params.friction)
            ratio = sim.comm.bcast(None if balance is None else balance["unbalanced_force_ratio"], root=0)
            if ratio <= params.unbalanced_force_ratio:
                recorder.record(sim, 0.0, forces, contacts)
                break
        if fast:
            sim.set_wall_velocities(-OUTWARD * FAST_APPROACH_SPEEDUP * v_max)
        elif within and not approaching:
            sim.set_wall_velocities(np.zeros(4))  # on target: the walls hold still while the sample settles
        else:
            sim.set_wall_velocities(servo.velocities(forces, contacts, walls, target, tau, v_max))
        sim.run(SERVO_INTERVAL_STEPS)
        recorder.record(sim, 0.0, forces, contacts)
        cycle += 1
        if cycle % 50 == 0:
            sim.rebalance()  # the walls close in: the sample shrinks away from the cuts
            mode = ("fast approach" if fast else "approach, dashpots on" if approaching
                    else f"unbalanced {ratio:.2e}" if math.isfinite(ratio) else "settling")
            _progress("pack", sim, 0.0, stresses, started, f"solid fraction {fraction:.3f} {mode} ")
        after_interval(recorder, {"cycle": cycle, "ratio": ratio, "approaching": approaching, "own_from": own_from,
                                  "servo": servo.state()}, cycle % PACK_CHECKPOINT_INTERVALS == 0)
        if sim.step > params.max_steps:
            raise StageError(
                f"packing did not reach {target:.0f} Pa within {params.stress_tolerance:.0%} and unbalanced-force "
                f"ratio {params.unbalanced_force_ratio} in {params.max_steps} steps (last ratio {ratio:.2e}); raise "
                f"dem.max_stage_steps, loosen dem.stress_tolerance / dem.unbalanced_force_ratio, or lower "
                f"dem.timestep_factor (a ratio that stays high is integration noise: at 0.5 it stayed near 7e-2)"
            )
    sim.set_wall_velocities(np.zeros(4))
    recorder.frame(sim, 0.0, params.friction)
    _progress("pack", sim, 0.0, stresses, started, f"done, unbalanced {ratio:.2e} ")
    return {"unbalanced_force_ratio": ratio, "worst_wall_deviation": float(np.abs(stresses / target - 1).max()),
            "axis_stress_Pa": [float(stresses[:2].mean()), float(stresses[2:].mean())], "steps": sim.step,
            "equilibrium_damping": {"local_damping": sim.local_damping,
                                    "contact_damping_ratio": sim.contact_damping_ratio},
            "steps_with_own_damping": sim.step - own_from}


def shear(sim: Simulation, state: AssemblyState, params: ShearParams, recorder: Recorder,
          after_interval: AfterInterval, height0: float) -> dict[str, float]:
    """Compress axially at a constant rate with servo-controlled lateral walls to the final strain.

    The lateral walls' servo runs inside LAMMPS at every step (:meth:`Simulation.servo_lateral_walls`);
    between runs the driver only sets its gains from the walls' contacts
    (:func:`~gsmtools.dem.servo.lateral_gains`) and moves the axial walls. A stage resumed from a
    checkpoint goes on with the servo's integral the simulation carried over
    (:meth:`~gsmtools.dem.simulation.Simulation.resume_state`).
    """
    interval = servo_interval_steps(params)
    target, dt = params.confining_stress_Pa, params.timestep_s
    v_axial = 0.5 * params.axial_strain_rate_per_s * height0
    v_max = LATERAL_SPEED_LIMIT * v_axial
    sim.servo_lateral_walls(LATERAL_INTEGRAL / dt)
    velocities = np.zeros(4)
    strain = (height0 - (sim.walls()[3] - sim.walls()[2])) / height0
    next_frame = params.output_strain_interval * recorder.count
    next_ckpt = params.checkpoint_strain_interval * (np.floor(strain / params.checkpoint_strain_interval) + 1)
    started, cycle = time.perf_counter(), 0
    if recorder.count == 0:
        recorder.frame(sim, strain, params.friction)
        next_frame = params.output_strain_interval
    while strain < params.final_axial_strain - 1e-12:
        forces, contacts = sim.wall_forces()
        gains = lateral_gains(contacts, sim.lateral_dashpots(), sim.walls(), params.kn_wall_N_m, dt, v_max, target)
        sim.set_lateral_servo(gains, target)
        ramp = min(1.0, (strain + 0.05 * AXIAL_RAMP_STRAIN) / AXIAL_RAMP_STRAIN)
        velocities[2], velocities[3] = ramp * v_axial, -ramp * v_axial
        sim.set_wall_velocities(velocities)
        remaining = (params.final_axial_strain - strain) * height0 / (2 * ramp * v_axial * dt)
        sim.run(int(min(interval, max(1, np.ceil(remaining)))))
        walls = sim.walls()
        strain = (height0 - (walls[3] - walls[2])) / height0
        forces, contacts = sim.wall_forces()
        recorder.record(sim, strain, forces, contacts)
        cycle += 1
        if strain >= next_frame - 1e-12 or strain >= params.final_axial_strain - 1e-12:
            recorder.frame(sim, strain, params.friction)
            next_frame += params.output_strain_interval
            sim.rebalance()
        due = strain >= next_ckpt
        if due:
            next_ckpt += params.checkpoint_strain_interval
        after_interval(recorder, {}, due)
        if cycle % (50 * SERVO_INTERVAL_STEPS // interval) == 0:
            _progress("shear", sim, strain, wall_stresses(forces, walls), started)
        if sim.step > params.max_steps:
            raise StageError(f"shearing exceeded {params.max_steps} steps at strain {strain:.3f}; raise "
                             f"dem.max_stage_steps or dem.axial_strain_rate_per_s")
    summary = {**lateral_deviations(np.array(recorder.history["wall_stress"]),
                                    np.array(recorder.history["axial_strain"]), target, params.final_axial_strain),
               "servo_interval_steps": interval, "steps": sim.step}
    if sim.rank == 0:
        summary["quasi_static"] = quasi_static_summary(recorder, params)
        log.info("shear: quasi-static evidence %s", summary["quasi_static"])
    return summary


def quasi_static_summary(recorder: Recorder, params: ShearParams) -> dict[str, float]:
    """The quasi-static evidence of a finished shearing stage (rank 0):
    :func:`gsmtools.analysis.quasistatic.quasi_static_evidence` over its frames and wall history."""
    rows = [frame_balance_of(recorder, frame, params.friction) for frame in recorder.frames]
    return quasi_static_evidence(np.array([f["strain"] for f in recorder.frames]),
                                 np.array([r["stress_difference_xx"] for r in rows]),
                                 np.array([r["stress_difference_yy"] for r in rows]),
                                 np.array([r["unbalanced_force_ratio"] for r in rows]),
                                 np.array(recorder.history["axial_strain"]), np.array(recorder.history["wall_stress"]),
                                 params.inertial_number)


def lateral_deviations(wall_stress: np.ndarray, strain: np.ndarray, target: float, final: float) -> dict[str, float]:
    """How far the lateral walls' stress (``wall_stress[:, :2]``, Pa, per servo interval) strayed from ``target``.

    Relative figures: the worst single wall and interval, overall and after the first 1 % of
    strain; the mean absolute deviation after 1 %, of each wall (mean of the two) and of the
    pair's mean; and the worst deviation of one wall, and of the pair's mean, averaged over each
    1 % of strain (what the sample felt, not one interval's noise).
    """
    lateral = wall_stress[:, :2] / target - 1.0
    settled = strain >= min(0.01, final / 2)
    if not settled.any():  # too short a run for the figures after 1 %
        return {"worst_lateral_deviation": float(np.abs(lateral).max()) if len(lateral) else float("nan"),
                **dict.fromkeys(("worst_lateral_deviation_after_1pct", "mean_abs_lateral_deviation_after_1pct",
                                 "mean_abs_wall_deviation_after_1pct", "worst_lateral_deviation_per_1pct_strain",
                                 "worst_wall_deviation_per_1pct_strain"), float("nan"))}
    late = lateral[settled]
    end = min(float(strain.max()), final)  # the final strain (the last run may pass it by round-off) closes
    last = np.floor(max(end - 1e-6, 0.0) / 0.01)  # the last window
    bins = np.minimum(np.floor(strain[settled] / 0.01), last).astype(np.int64)
    windows = np.array([late[bins == b].mean(axis=0) for b in np.unique(bins)])  # (windows, 2)
    return {
        "worst_lateral_deviation": float(np.abs(lateral).max()),
        "worst_lateral_deviation_after_1pct": float(np.abs(late).max()),
        "mean_abs_lateral_deviation_after_1pct": float(np.abs(late.mean(axis=1)).mean()),
        "mean_abs_wall_deviation_after_1pct": float(np.abs(late).mean()),
        "worst_lateral_deviation_per_1pct_strain": float(np.abs(windows.mean(axis=1)).max()),
        "worst_wall_deviation_per_1pct_strain": float(np.abs(windows).max()),
    }
