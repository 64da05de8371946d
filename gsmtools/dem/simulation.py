"""A running LAMMPS assembly under MPI: set-up from a state, short runs, walls, gathers.

Every MPI rank holds one :class:`Simulation`; all methods are collective (every rank
calls them in the same order). Gathered per-contact and per-body tables are returned on
rank 0 and ``None`` elsewhere, unless a method says otherwise.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gsmtools.dem import lammps_env
from gsmtools.dem.damping import BodyDamping
from gsmtools.dem.deck import fill, read_templates, safe_path, write_data_file, write_rigid_file
from gsmtools.dem.plugins import gsm_plugin
from gsmtools.dem.state import AssemblyState, with_body_mass_scale

WALLS = ("xlo", "xhi", "ylo", "yhi")
CONTACT_COMPUTES = ("pairs", "pairids")  # the computes of contacts.lmp
log = logging.getLogger("gsmtools")
_INTO_SAMPLE = np.array([1.0, -1.0, 1.0, -1.0])  # sign turning a wall's x or y force into "push inwards"


class StageError(RuntimeError):
    """A DEM stage that crashed, blew up or did not converge; the message says what to change."""


@dataclass(frozen=True, kw_only=True)
class Physics:
    """Contact law, damping and integration settings of a stage (SI units, per metre of thickness).

    kn_particle, kn_wall : normal contact stiffness of disc-disc and disc-wall contacts, N/m
    kn_ks_ratio : normal over tangential stiffness, dimensionless
    friction, wall_friction : Coulomb friction coefficients, dimensionless
    local_damping : Cundall local damping coefficient of every body, in [0, 1)
    local_damping_affine : damp velocities relative to the walls' affine deformation, not the lab frame
    local_damping_conserves_momentum : take the damping's net force on all bodies back from them as a
        uniform acceleration (:mod:`gsmtools.dem.damping`)
    contact_damping_ratio : viscous dashpot of every contact as a fraction of critical, in [0, 1)
        (0: no dashpots, the paper's PFC set-up)
    timestep : s
    skin : neighbour-list skin, m
    servo_steps : timesteps between two servo updates
    """

    kn_particle: float
    kn_wall: float
    kn_ks_ratio: float
    friction: float
    wall_friction: float
    local_damping: float
    contact_damping_ratio: float
    timestep: float
    skin: float
    servo_steps: int
    local_damping_affine: bool = False
    local_damping_conserves_momentum: bool = False

    def __post_init__(self) -> None:
        if not 0.0 <= self.local_damping < 1.0:
            raise ValueError(f"local damping must lie in [0, 1), got {self.local_damping!r}")
        if not 0.0 <= self.contact_damping_ratio < 1.0:
            raise ValueError(f"contact damping ratio must lie in [0, 1), got {self.contact_damping_ratio!r}")

    @property
    def restitution(self) -> float:
        """Coefficient of restitution of a contact with :attr:`contact_damping_ratio` (1 without dashpots)."""
        zeta = self.contact_damping_ratio
        return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))

    def wall_dashpot(self, body_mass: np.ndarray) -> np.ndarray:
        """Dashpot of a disc-wall contact, N s/m per m: 2 zeta sqrt(kn_wall m) for a disc of a body of
        mass ``body_mass`` (kg/m); zeros without dashpots."""
        return 2.0 * self.contact_damping_ratio * np.sqrt(self.kn_wall * np.asarray(body_mass, dtype=np.float64))


def ghost_cutoff(state: AssemblyState, skin: float) -> float:
    """Ghost-atom cutoff, m: a contact (two largest discs plus skin) or a whole clump, if larger.

    ``fix rigid/small`` needs every disc of a body within the ghost cutoff of its centre.
    """
    a, b = state.atoms, state.bodies
    contact = 2.0 * float(a["radius"].max()) + skin
    if len(b["body_id"]) == 0:
        return contact
    index = {int(bid): i for i, bid in enumerate(b["body_id"])}
    rigid = np.flatnonzero(a["atom_type"] == 1)
    rows = np.array([index[int(bid)] for bid in a["atom_body"][rigid]])
    reach = np.hypot(a["x"][rigid] - b["com_x"][rows], a["y"][rigid] - b["com_y"][rows]) + a["radius"][rigid]
    return max(contact, float(reach.max()) + skin)


def processor_grid(ranks: int, width: float, height: float) -> tuple[int, int]:
    """Ranks along x and y (``px * py = ranks``) whose sub-domains of a ``width`` x ``height``
    sample have the shortest boundary, so the fewest ghost discs: slabs across a tall sample.

    LAMMPS would choose from the box, which is twice the sample's width (room for the
    lateral walls to move out), and cut the sample along its length.
    """
    grids = [(px, ranks // px) for px in range(1, ranks + 1) if ranks % px == 0]
    return min(grids, key=lambda g: (width / g[0] + height / g[1], g[0]))


def law_values(physics: Physics) -> dict[str, float]:
    """The numbers of the contact-law templates (pair and wall law) for ``physics``."""
    return {"kn_particle": physics.kn_particle, "kt_particle": physics.kn_particle / physics.kn_ks_ratio,
            "friction": physics.friction, "restitution": physics.restitution,
            "xgammat": math.sqrt(1.0 / physics.kn_ks_ratio), "kn_wall": physics.kn_wall,
            "kt_wall": physics.kn_wall / physics.kn_ks_ratio, "wall_friction": physics.wall_friction}


def damping_values(physics: Physics) -> dict[str, float | int]:
    """The numbers of the body damping template (``damping.lmp``) for ``physics``."""
    return {"local_damping": physics.local_damping, "affine_frame": int(physics.local_damping_affine),
            "conserve_momentum": int(physics.local_damping_conserves_momentum)}


@dataclass(frozen=True)
class Resume:
    """Where a :class:`Simulation` resumed from a checkpoint starts.

    restart_file : Path
        LAMMPS restart file (:meth:`Simulation.write_restart`); LAMMPS wrote the rigid bodies'
        file beside it, ``restart_file`` + ``.rigid``, when the assembly has rigid bodies.
    carried : dict
        What the restart file does not keep (:meth:`Simulation.resume_state`).
    """

    restart_file: Path
    carried: dict

    @property
    def rigid_file(self) -> Path:
        return self.restart_file.with_name(self.restart_file.name + ".rigid")


def stage_deck(values: dict, physics: Physics, forces: str = "", templates: dict[str, str] | None = None) -> str:
    """The LAMMPS input of a stage: the templates filled with ``values``, in the order they must run.

    ``forces``: further commands that add forces (numbers only), placed before the damping so
    that it damps them too (the tests' constant forces). Without local damping the damping
    fixes are left out. When ``values`` names the compiled plugin's ``plugin_file`` it is
    loaded, the bodies are damped and the wall forces summed by it; else the Python callback
    damps them and ``compute reduce`` sums the forces. The atoms come from ``values``'
    ``restart_file`` when it names one (a resumed stage), else from its ``data_file``.
    """
    plugin = "plugin_file" in values
    pair = "pair_viscous.lmp" if physics.contact_damping_ratio > 0 else "pair_elastic.lmp"
    damping = (("damping.lmp" if plugin else "damping_callback.lmp",) if physics.local_damping > 0 else ())
    templates = read_templates() if templates is None else templates
    atoms = "atoms_restart.lmp" if "restart_file" in values else "atoms.lmp"
    names = ("settings.lmp", *(("plugin.lmp",) if plugin else ()), atoms, "system.lmp", pair, "contacts.lmp",
             "walls.lmp", "wall_law.lmp", "wall_forces_plugin.lmp" if plugin else "wall_forces.lmp")
    decks = [fill(name, values, templates) for name in names]
    return "\n".join([*decks, forces, *(fill(name, values, templates) for name in (*damping, "bodies.lmp"))])


def body_mass_of_atoms(state: AssemblyState) -> np.ndarray:
    """Mass (kg/m) of the body each atom belongs to, by atom index: its rigid body's, or its own."""
    a, b = state.atoms, state.bodies
    mass = a["mass"].astype(np.float64).copy()
    rigid = np.flatnonzero(a["atom_type"] == 1)
    if rigid.size:
        by_id = dict(zip(b["body_id"].astype(np.int64).tolist(), b["mass"].astype(np.float64).tolist()))
        mass[rigid] = [by_id[int(i)] for i in a["atom_body"][rigid]]
    return mass


class Simulation:
    """One LAMMPS instance holding ``state``, with the decks of ``templates/`` filled by ``physics``.

    Parameters
    ----------
    comm : mpi4py communicator
    state : AssemblyState
        Where to start (the same on every rank).
    physics : Physics
    workdir : Path
        Folder for the data and rigid-body files (letters, digits, ``/._-`` only).
    mass_scale : (B,) ndarray, optional
        Factor on the mass and inertia LAMMPS integrates body ``b`` with (``mass_scale[b - 1]``);
        the snapshots and frames keep reporting the true masses of ``state``.
    forces : str, optional
        LAMMPS commands that add forces (numbers only), run before the damping (see :func:`stage_deck`).
    resume : Resume, optional
        Resume a stage from a checkpoint: the discs, their contacts' tangential history, the
        step and the time from its restart file, the rest from ``resume.carried``; ``state``
        is the checkpoint's (the same assembly). The first wall forces read are those of the
        interval before the checkpoint, and no interval is run at rest.
    """

    def __init__(self, comm, state: AssemblyState, physics: Physics, workdir: Path,
                 mass_scale: np.ndarray | None = None, forces: str = "", resume: Resume | None = None) -> None:
        self.comm, self.physics = comm, physics
        self.rank = comm.Get_rank()
        data, rigid = workdir / "assembly.data", workdir / "bodies.rigid"
        if self.rank == 0:
            workdir.mkdir(parents=True, exist_ok=True)
        inertial = state if mass_scale is None else with_body_mass_scale(state, mass_scale)
        if self.rank == 0:
            if resume is None:
                write_data_file(data, inertial)
            write_rigid_file(rigid, inertial)  # a resumed stage's rigid bodies come from LAMMPS' own file, if any
        comm.Barrier()
        carried = {} if resume is None else resume.carried
        self.atom_body = state.atoms["atom_body"].astype(np.int64)
        self.atom_type = state.atoms["atom_type"].astype(np.int64)
        self.radius = state.atoms["radius"].copy()
        self.atom_mass = state.atoms["mass"].copy()
        self._body_mass = body_mass_of_atoms(inertial)  # what LAMMPS integrates, per atom, kg/m
        self.bodies = {k: v.copy() for k, v in state.bodies.items()}
        self.angle0 = dict(zip(state.bodies["body_id"].astype(np.int64).tolist(), state.bodies["angle"].tolist()))
        self.time0 = float(carried.get("time0", state.time))  # the stage's time when this LAMMPS run's time was 0
        self.n_atoms = state.n_atoms
        self._started = False
        self._locals_current = False  # may the contact computes be read now (:meth:`_current_locals`)
        self._before_next_run: list[str] = []  # decks that change the set-up: applied just before a run
        # the last step's wall contacts (:meth:`wall_contacts`)
        self._wall_rows: tuple[int, np.ndarray | None] = (-1, None)
        self._wall_speeds = np.array(carried.get("wall_speeds", np.zeros(4)))  # what the driver set, m/s
        # how fast each wall moved in the last run, m/s
        self._measured_speeds = np.array(carried.get("measured_speeds", np.zeros(4)))
        self._lateral_sums = list(carried.get("lateral_sums", (0.0, 0.0)))  # the lateral servo's integrals, m
        self._pending_forces = None if resume is None else np.array(carried["wall_forces"])  # until the first run
        self._servo = False
        self.lmp = lammps_env.open_lammps(comm=comm)
        xlo, xhi, ylo, yhi = state.walls
        if resume is not None and len(state.bodies["body_id"]):
            rigid = resume.rigid_file
        values = {
            "data_file": data, "rigid_file": rigid, "skin_m": physics.skin, "timestep_s": physics.timestep,
            "ghost_cutoff_m": ghost_cutoff(state, physics.skin),
            "wall_reach_m": float(state.atoms["radius"].max()) + physics.skin,
            "xlo": xlo, "xhi": xhi, "ylo": ylo, "yhi": yhi,
            **dict(zip(("procs_x", "procs_y"), processor_grid(comm.Get_size(), xhi - xlo, yhi - ylo))),
            **law_values(physics), **damping_values(physics),
        }
        if resume is not None:
            values["restart_file"] = resume.restart_file
        built = gsm_plugin() if self.rank == 0 else None
        plugin, note = comm.bcast(built, root=0)
        if self.rank == 0:
            log.info("%s", note)
        if plugin is not None:
            values["plugin_file"] = plugin
        self._templates = read_templates()  # read once: the decks of this stage all come from the same texts
        self.commands(stage_deck(values, physics, forces, self._templates)
                      + "\nvariable speed atom sqrt(vx*vx+vy*vy)\ncompute vmax all reduce max v_speed\n")
        self.local_damping, self.contact_damping_ratio = physics.local_damping, physics.contact_damping_ratio
        """The damping now: local damping coefficient, contact dashpots as a fraction of critical
        (:meth:`set_damping`)."""
        self._plugin = plugin
        # per wall (WALLS order): the force reference wallmean averages, and (compute, index) of its contacts
        self._wall_sums = ([(f"c_walls[{i + 1}]", ("walls", i + 4)) for i in range(4)] if plugin else
                           [(f"c_f{name}[1]", (f"f{name}", 1)) for name in WALLS])
        self.body_damping = "none" if physics.local_damping == 0 else "plugin" if plugin else "python"
        """How the bodies are damped: ``"plugin"`` (compiled), ``"python"`` (the fallback) or ``"none"``."""
        if self.body_damping == "python":
            self._damping = BodyDamping(self.lmp, comm, physics.local_damping, self.atom_body,
                                        physics.local_damping_affine, physics.local_damping_conserves_momentum)
            self._damping.attach("bodydamping")
            if "damping_walls" in carried:  # the plugin keeps this in the restart file
                self._damping.restore_wall_state(carried["damping_walls"])
        self.commands("thermo_style custom step atoms c_vmax\nthermo_modify lost error norm no\nthermo 0")
        self.run(0)  # set-up: forces, neighbour lists, wall contact arrays exist before anything is read
        if resume is not None:
            self.rebalance()  # after the set-up, where the contact history was taken back from the restart file
        # mean wall forces over each servo interval (the servo and the records use these, not the
        # noisy value of one step); defined after the set-up so that it never averages unset arrays
        every = max(1, physics.servo_steps // 10)  # 10 samples an interval: sampling each step costs 3x a step
        self.commands(f"fix wallmean all ave/time {every} {physics.servo_steps // every} {physics.servo_steps} "
                      + " ".join(ref for ref, _ in self._wall_sums))
        # one interval at rest, so that the first wall forces read are a mean and not the unset
        # value (0): a shearing servo that read it drove the lateral walls in to 20 times the target
        # (a resumed stage reads the mean of the interval before its checkpoint instead)
        if resume is None:
            self.run(physics.servo_steps)

    # ---- running ------------------------------------------------------------------------
    def commands(self, text: str) -> None:
        """Run LAMMPS input ``text`` (numbers and checked paths only); the next run sets up again,
        so that new fixes, styles or a new decomposition take effect."""
        try:
            self.lmp.commands_string(text)
        except Exception as exc:  # LAMMPS raises a bare Exception carrying its message and input line
            raise StageError(f"LAMMPS refused the deck: {exc}") from None
        self._started = False
        self._locals_current = False

    def run(self, steps: int) -> None:
        """Advance ``steps`` timesteps; a crash, lost atoms or NaN raise :class:`StageError`.

        A run that sets up again first applies what waits for it (:meth:`set_damping`,
        :meth:`rebalance`) and defines the contact computes again (``contacts.lmp``: lists built
        before the set-up would be taken as current after it)."""
        if self._before_next_run:
            self.commands("\n".join(self._before_next_run))
            self._before_next_run = []
        setup = not self._started
        if setup:
            self.commands("\n".join(f"uncompute {c}" for c in CONTACT_COMPUTES) + "\n"
                          + fill("contacts.lmp", {}, self._templates))
        flags = "" if not self._started else " pre no post no"
        walls = self.walls()
        try:
            self._select_near_walls(steps)
            self.lmp.command(f"run {int(steps)}{flags}")
        except Exception as exc:
            raise StageError(
                f"LAMMPS stopped at step {self.step}: {exc}; the run is unstable: lower dem.timestep_factor "
                f"or the loading rate"
            ) from None
        self._started = True
        self._locals_current = setup  # the contact computes' lists are built at their first read from now
        if steps > 0:
            self._measured_speeds = np.abs(self.walls() - walls) / (steps * self.physics.timestep)
            self._pending_forces = None
        if self.lmp.get_natoms() != self.n_atoms:
            raise StageError(f"atoms were lost at step {self.step} ({self.lmp.get_natoms()} of {self.n_atoms} left); "
                             f"lower dem.timestep_factor")
        vmax, nonfinite = self.max_speed(), self.nonfinite_discs()
        if nonfinite or not math.isfinite(vmax):
            raise StageError(f"non-finite velocities at step {self.step} ({nonfinite} of {self.n_atoms} discs): the "
                             f"run blew up; lower dem.timestep_factor")

    def nonfinite_discs(self) -> int:
        """How many discs have a non-finite velocity or spin (all ranks): LAMMPS' ``reduce max``
        of the speed skips NaN, so :meth:`max_speed` alone does not see them."""
        nlocal = int(self.lmp.extract_global("nlocal"))
        bad = 0
        if nlocal:
            v = self.lmp.numpy.extract_atom("v")[:nlocal, :2]
            omega = self.lmp.numpy.extract_atom("omega")[:nlocal, 2]
            bad = int(np.count_nonzero(~(np.isfinite(v).all(axis=1) & np.isfinite(omega))))
        return int(self.comm.allreduce(bad))

    def write_restart(self, path: Path) -> None:
        """Write a LAMMPS restart file of the assembly now (collective; rank 0 writes it, and
        ``path`` + ``.rigid`` with the rigid bodies). LAMMPS moves discs between ranks to write it:
        the next run sets up again."""
        self.commands(f"write_restart {safe_path(path)}")

    def resume_state(self) -> dict:
        """What a LAMMPS restart file does not keep and :class:`Resume` needs (JSON-able; the same
        on every rank): the stage's time offset, the walls' set and measured speeds, the mean wall
        forces of the last interval, the lateral servo's integrals (``lateral_servo.lmp``) and,
        with the Python damping, its walls' state (the compiled plugin's is in the restart file)."""
        sums = self._lateral_sums
        if self._servo:
            sums = [float(self.lmp.extract_variable(f"sum{w}")) for w in ("lo", "hi")]
        forces, _ = self.wall_forces()
        carried = {"time0": self.time0, "wall_speeds": self._wall_speeds.tolist(),
                   "measured_speeds": self._measured_speeds.tolist(), "wall_forces": forces.tolist(),
                   "lateral_sums": list(sums)}
        if self.body_damping == "python":
            carried["damping_walls"] = self._damping.wall_state()
        return carried

    def set_damping(self, local_damping: float, contact_damping_ratio: float) -> None:
        """From the next run on the bodies' local damping is ``local_damping`` and every contact,
        disc-disc and disc-wall, carries dashpots of ``contact_damping_ratio`` of critical (0: none).

        The commands wait for :meth:`run`: a replaced pair style is not set up until a run, and
        ``compute pair/local`` read in between (:meth:`contacts`) walks freed neighbour lists
        (a segmentation fault on one rank in one of six 2-rank packings).

        The pair law is replaced (``pair_elastic.lmp`` / ``pair_viscous.lmp``) and the wall and
        damping fixes in place (``wall_law.lmp``, ``damping*.lmp``), which drops the contacts'
        tangential history: meant for frictionless packing, where it holds none. Local damping
        can only be changed where the stage has it (the fixes must come before the rigid
        integrator's). The lateral servo's dashpot term (``d_walldashpot``) is not updated:
        not for shearing.
        """
        if local_damping > 0 and self.physics.local_damping == 0:
            raise ValueError("local damping can only be switched on in a stage that has it")
        physics = dataclasses.replace(self.physics, local_damping=float(local_damping),
                                      contact_damping_ratio=float(contact_damping_ratio))
        values = {**law_values(physics), **damping_values(physics)}
        t = self._templates
        decks = [fill("pair_viscous.lmp" if contact_damping_ratio > 0 else "pair_elastic.lmp", values, t),
                 fill("wall_law.lmp", values, t)]
        if self.body_damping == "plugin":
            decks.append(fill("damping.lmp", {**values, "plugin_file": self._plugin}, t))
        self._before_next_run.extend(decks)
        if self.body_damping == "python":
            self._damping.alpha = physics.local_damping
        self.local_damping, self.contact_damping_ratio = physics.local_damping, physics.contact_damping_ratio

    def rebalance(self) -> None:
        """Before the next run, move the cuts between the ranks' sub-domains to where the discs
        are then (the walls have moved them); nothing on one rank. Deferred to :meth:`run` like
        :meth:`set_damping`: discs change ranks, and the neighbour lists that the local computes
        walk are rebuilt only by a run's set-up."""
        if self.comm.Get_size() > 1:
            self._before_next_run.append("balance 1.0 shift xy 20 1.0")

    def _select_near_walls(self, steps: int) -> None:
        """Put in group ``nearwall`` every disc that can touch a wall within ``steps`` steps.

        A disc can if it is within the largest disc diameter, the skin, and what it and the wall
        can travel meanwhile (both at their present speeds, doubled) of the wall. A wall's speed
        is the larger of what the driver set and what it did in the last run (the lateral servo
        of shearing moves the walls inside LAMMPS).
        """
        wall_speed = float(np.maximum(np.abs(self._wall_speeds), self._measured_speeds).max())
        travel = 2.0 * steps * self.physics.timestep * (self.max_speed() + wall_speed)
        walls = self.walls()
        half = 0.49 * min(walls[1] - walls[0], walls[3] - walls[2])  # all discs, as a region LAMMPS accepts
        reach = min(2.0 * float(self.radius.max()) + self.physics.skin + travel, half)
        self.lmp.set_internal_variable("reach", reach)
        self.lmp.commands_string("group nearwall clear\ngroup nearwall region inner")

    @property
    def uses_plugin(self) -> bool:
        """Whether the compiled plugin damps the bodies, sums the wall forces and runs the lateral servo."""
        return self._plugin is not None

    @property
    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    @property
    def elapsed(self) -> float:
        """Simulated time of this LAMMPS instance, s (its ``time`` thermo keyword)."""
        return float(self.lmp.get_thermo("time"))

    @property
    def time(self) -> float:
        """Simulated time of the stage, s, across restarts from checkpoints."""
        return self.time0 + self.elapsed

    def max_speed(self) -> float:
        """Largest disc speed, m/s."""
        return float(self.lmp.extract_compute("vmax", 0, 0))

    # ---- walls --------------------------------------------------------------------------
    def walls(self) -> np.ndarray:
        """Current (xlo, xhi, ylo, yhi), m."""
        return np.array([float(self.lmp.extract_variable(w)) for w in WALLS])

    def set_wall_velocities(self, velocities: np.ndarray) -> None:
        """From now on wall ``i`` moves at ``velocities[i]`` m/s along +x or +y (plus, for the
        x walls, what the lateral servo adds, if it runs)."""
        now, t = self.walls(), self.elapsed
        self._wall_speeds = np.asarray(velocities, dtype=np.float64).copy()
        lmp = self.lmp
        opening = np.array([-float(lmp.extract_variable("xopenlo")), float(lmp.extract_variable("xopenhi")), 0.0, 0.0])
        lmp.set_internal_variable("t0", t)
        for name, pos, vel in zip(WALLS, now - opening, velocities):  # the servo's travel is added to x0
            lmp.set_internal_variable(f"{name}0", float(pos))
            lmp.set_internal_variable(f"v{name}", float(vel))

    def servo_lateral_walls(self, integral_rate: float) -> None:
        """Start the lateral walls' servo inside LAMMPS (``templates/lateral_servo.lmp``, its law
        by the compiled plugin or by ``fix controller``), its
        integral part at ``integral_rate`` (1/s); the walls stay at rest until
        :meth:`set_lateral_servo` gives it gains. A resumed stage's servo goes on with the integrals
        of its checkpoint (:meth:`resume_state`)."""
        values = {"integral_rate": integral_rate, "sum_lo": self._lateral_sums[0], "sum_hi": self._lateral_sums[1]}
        law = "lateral_servo_law_plugin.lmp" if self._plugin else "lateral_servo_law.lmp"
        self.commands("\n".join(fill(name, values, self._templates) for name in ("lateral_servo.lmp", law)))
        self._servo = True
        nlocal = int(self.lmp.extract_global("nlocal"))
        if nlocal:
            ids = self.lmp.numpy.extract_atom("id")[:nlocal].astype(np.int64)
            self.lmp.numpy.extract_atom("d_walldashpot")[:nlocal] = self.physics.wall_dashpot(self._body_mass[ids - 1])

    def set_lateral_servo(self, gains: np.ndarray, target_Pa: float) -> None:
        """From now on the xlo and xhi walls move at ``gains`` (m/s per Pa) times their stress error
        from ``target_Pa`` (plus the servo's integral part)."""
        walls = self.walls()
        height = walls[3] - walls[2]
        self.lmp.set_internal_variable("gain_xlo", float(gains[0]) / height)
        self.lmp.set_internal_variable("gain_xhi", float(gains[1]) / height)
        self.lmp.set_internal_variable("force0", target_Pa * height)

    def lateral_dashpots(self) -> np.ndarray:
        """Summed dashpots (N s/m per m) of the contacts of the xlo and xhi walls (lateral servo only)."""
        return np.array([float(self.lmp.extract_compute(f"dashpot_{w}", 0, 0)) for w in ("xlo", "xhi")])

    def wall_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """Force each wall pushes into the sample (N/m), the mean over the last interval, and its number
        of contacts now (same on all ranks); resumed, the mean of the checkpoint's until the first run."""
        forces, contacts = np.zeros(4), np.zeros(4)
        for i, (_, (compute, index)) in enumerate(self._wall_sums):
            contacts[i] = float(self.lmp.numpy.extract_compute(compute, 0, 1)[index])
            forces[i] = _INTO_SAMPLE[i] * float(self.lmp.extract_fix("wallmean", 0, 1, i))
        if self._pending_forces is not None:
            forces = self._pending_forces.copy()
        if not np.all(np.isfinite(forces)):
            raise StageError(f"non-finite wall forces at step {self.step}: the run blew up; lower dem.timestep_factor")
        return forces, contacts

    # ---- gathers ------------------------------------------------------------------------
    def _gather_rows(self, local: np.ndarray | None, width: int) -> np.ndarray | None:
        rows = np.zeros((0, width)) if local is None else np.asarray(local, dtype=np.float64).reshape(-1, width)
        parts = self.comm.gather(rows, root=0)
        return np.concatenate(parts) if self.rank == 0 else None

    def _atoms(self, name: str, count: int) -> np.ndarray:
        """Per-atom property ordered by atom id (all ranks)."""
        data = self.lmp.gather_atoms(name, 1, count)
        return np.ctypeslib.as_array(data).reshape(self.n_atoms, count).copy()

    def _local_atom_rows(self, fix_id: str, width: int) -> np.ndarray | None:
        nlocal = int(self.lmp.extract_global("nlocal"))
        if nlocal == 0:
            return None
        ids = self.lmp.numpy.extract_atom("id")[:nlocal].astype(np.float64)
        table = self.lmp.numpy.extract_fix(fix_id, 1, 2)[:nlocal]
        return np.column_stack([ids, table[:, :width]])

    def contacts(self) -> dict[str, np.ndarray] | None:
        """Disc-disc contacts (rank 0): ids, normal (from atom2 to atom1), forces on atom1, geometry."""
        self._current_locals()
        local, local_ids = self._local("pairs", 4), self._local("pairids", 2)
        counts = [0 if r is None else len(r) for r in (local, local_ids)]
        if counts[0] != counts[1]:
            raise StageError(f"compute pairs has {counts[0]} rows and pairids {counts[1]} at step {self.step}: their "
                             f"neighbour lists disagree (a bug: please report it)")
        pairs, ids = self._gather_rows(local, 4), self._gather_rows(local_ids, 2)
        x = self._atoms("x", 3)[:, :2]
        if self.rank != 0:
            return None
        a1, a2 = ids[:, 0].astype(np.int64), ids[:, 1].astype(np.int64)
        i1, i2 = a1 - 1, a2 - 1
        dist = pairs[:, 0]
        overlap = self.radius[i1] + self.radius[i2] - dist
        keep = overlap > 0
        a1, a2, i1, i2, dist, overlap, pairs = (a1[keep], a2[keep], i1[keep], i2[keep], dist[keep], overlap[keep],
                                                pairs[keep])
        normal = (x[i1] - x[i2]) / dist[:, None]
        point = x[i2] + normal * (self.radius[i2] - 0.5 * overlap)[:, None]
        return {
            "atom1": a1, "atom2": a2, "body1": self.atom_body[i1], "body2": self.atom_body[i2],
            "point": point, "normal": normal, "fn": pairs[:, 1], "ft": pairs[:, 2:4], "overlap": overlap,
        }

    def _current_locals(self) -> None:
        """Set up again (``run 0``) unless nothing ran or changed since the last set-up: the
        contact computes are only read right after one (``contacts.lmp``). Applies what waits
        for the next run (:meth:`set_damping`, :meth:`rebalance`); collective."""
        if not self._locals_current:
            self._wall_rows = (self.step, self._wall_contact_rows())
            self._started = False
            self.run(0)

    def _local(self, compute_id: str, width: int) -> np.ndarray | None:
        data = self.lmp.numpy.extract_compute(compute_id, 2, 2 if width > 1 else 1)
        return None if data is None else np.asarray(data).reshape(-1, width)

    def wall_contacts(self) -> dict[str, np.ndarray] | None:
        """Disc-wall contacts (rank 0): wall index, atom, body, contact point, force on the atom.

        Those the last step computed, also after :meth:`contacts` set up again: a set-up
        recomputes the wall forces with the lateral walls where their servo (``fix controller``,
        at the end of each step) has already moved them for the next step; at 1 /s in the demo
        box that is 0.6 of a wall contact's overlap further out, and the contacts read 40 %
        weaker than the walls' force over the step.
        """
        t = self._wall_rows[1] if self._wall_rows[0] == self.step else self._wall_contact_rows()
        if self.rank != 0:
            return None
        atom = t[:, 1].astype(np.int64)
        return {"wall": t[:, 0].astype(np.int64), "atom": atom, "body": self.atom_body[atom - 1],
                "force": t[:, 3:5], "point": t[:, 6:8]}

    def _wall_contact_rows(self) -> np.ndarray | None:
        """(C, 9) rows wall, atom id, then the wall fix's columns (rank 0; None elsewhere); collective."""
        tables = []
        for w, name in enumerate(WALLS):
            rows = self._gather_rows(self._local_atom_rows(f"w{name}", 7), 8)
            if self.rank == 0:
                rows = rows[rows[:, 1] > 0]
                tables.append(np.column_stack([np.full(len(rows), w), rows]))
        if self.rank != 0:
            return None
        return np.concatenate(tables) if tables else np.zeros((0, 9))

    def snapshot(self) -> AssemblyState:
        """The current state (all ranks): atoms by id, rigid bodies by body id."""
        x, v, omega = self._atoms("x", 3), self._atoms("v", 3), self._atoms("omega", 3)
        rig = self._gather_rows(self._local("bodies_local", 9), 9)
        rig = self.comm.bcast(rig, root=0)
        order = np.argsort(rig[:, 1])
        rig = rig[order]  # columns: id mol x y vx vy omegaz quatw quatk
        bodies = {k: v.copy() for k, v in self.bodies.items()}
        if not np.array_equal(rig[:, 1].astype(np.int64), bodies["body_id"].astype(np.int64)):
            raise StageError("rigid bodies were lost or renumbered; lower dem.timestep_factor")
        bodies.update(com_x=rig[:, 2], com_y=rig[:, 3], vx=rig[:, 4], vy=rig[:, 5], omega=rig[:, 6])
        angle0 = np.array([self.angle0[int(b)] for b in bodies["body_id"]])
        bodies["angle"] = angle0 + 2.0 * np.arctan2(rig[:, 8], rig[:, 7])
        atoms = {
            "atom_id": np.arange(1, self.n_atoms + 1), "atom_type": self.atom_type, "atom_body": self.atom_body,
            "radius": self.radius, "x": x[:, 0], "y": x[:, 1], "vx": v[:, 0], "vy": v[:, 1],
            "omega": omega[:, 2], "mass": self.atom_mass,
        }
        return AssemblyState(atoms, bodies, tuple(self.walls()), self.time)

    def close(self) -> None:
        self.lmp.close()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
