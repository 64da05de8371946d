"""PFC local (Cundall) damping of every body, rigid clump or lone disc, at every LAMMPS step.

The paper damps its bodies with PFC's local damping of 0.7 (Cundall 1987): the net force F
and the net moment M of each body get a damping force and moment

    F_d,k = -alpha |F_k| sign(V_k - A_k)   (k = x, y),        M_d = -alpha |M| sign(omega),

with V the velocity of the body's centre of mass and omega its angular velocity, both at
the half step (what the leapfrog scheme moves the body with). A is the reference frame's
velocity at the body: 0 in the lab frame (PFC's), or, in the affine frame, the velocity of
the homogeneous deformation the four walls impose, A_x = u_xlo + (x - xlo) (u_xhi - u_xlo) / W,
A_y likewise. The damping never adds energy in its frame (F_d . (V - A) <= 0), vanishes
for a body in equilibrium (F = 0) and does not resist steady motion in that frame: under
balanced forces a body at rest stays at rest and a moving one keeps its velocity. A body
pushed along its motion accelerates at (1 - alpha) F / m, one pushed against it decelerates
at (1 + alpha) |F| / m.

Why the affine frame: in the lab frame the damping opposes the bulk deformation itself.
The zero-mean fluctuations of a sheared body's contact force are damped by the sign of its
velocity, which is mostly the sign of its affine velocity: a drag of about alpha times the
force fluctuation against the deformation, which only a systematic net contact force along
the deformation can balance. The contact stress of Eq. 13 then differs from the walls' by
that force weighted by position (measured on the demo's SC0B at I = 1e-3 to 30 % strain: a
gap of 15 % (median) and 28 % (largest frame) in the lab frame, 1.5 % and 5.6 % in the affine
frame). In the paper's slow test (I ~ 7e-5) the drag is negligible; relative to the affine
field it is absent at any rate, and the two frames agree in the quasi-static limit.

Why conserve momentum (``conserve_momentum``): where the deformation is not affine (a shear
band, a block sliding on it) the signs of the bodies' relative velocities do not cancel, and
the damping forces add up to a net force on the whole sample, which only the walls can
balance: the top and bottom walls then disagree by that force (SC0B at I = 1e-3: 12.7 % on
1 %-strain means, the wall difference equal to the summed damping forces of a frame within
3 %). Taking the sum back from every disc in proportion to its mass, a uniform acceleration
that leaves the bodies' relative motion damped as before, cut it to 2.9 %, gaps unchanged.
It does work only on the sample's centre-of-mass motion (slow between walls) and vanishes where
PFC's law exerts no net force, so the two agree in the quasi-static limit.

It must act on the body, never on the discs of a clump one by one: inside a clump the discs
carry large contact forces that balance over the body, and their damping forces, each
opposing its disc's velocity, do not; the clump is held as if by static friction (measured on
a packing: 80 and 340 kPa on opposite walls with LAMMPS' per-disc ``fix damping/cundall``).

The law runs in the compiled plugin ``fix gsm/damping/body`` (``gsmtools/dem/cxx/``, built by
:mod:`gsmtools.dem.plugins`); :class:`BodyDamping` is the same law as a ``fix external``
callback, the fallback where no C++ compiler is found.
"""

from __future__ import annotations

import numpy as np

LMP_STYLE_LOCAL, LMP_TYPE_ARRAY = 2, 2  # lammps.constants (the module is not imported before MPI is loaded)
CENTRE_COMPUTE = "clumpcentres"
"""The ``compute rigid/local`` of ``templates/bodies.lmp`` that serves the damping: columns mol x y."""
WALLS = ("xlo", "xhi", "ylo", "yhi")


def cundall_damping(force: np.ndarray, velocity: np.ndarray, alpha: float) -> np.ndarray:
    """Cundall's damping of ``force`` for a body moving at ``velocity``, component by component.

    Parameters
    ----------
    force, velocity : ndarray of the same shape
        Net force (N/m) or moment (N m/m) of each body, and its velocity (m/s) or angular
        velocity (rad/s) in the damping's frame.
    alpha : float
        Damping coefficient in [0, 1).

    Returns
    -------
    ndarray
        ``-alpha |force| sign(velocity)``, same shape and unit as ``force``.
    """
    return -alpha * np.abs(force) * np.sign(velocity)


def affine_velocity(x: np.ndarray, y: np.ndarray, walls: np.ndarray,
                    speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity (m/s) of the homogeneous deformation of the walls at points (x, y) (m).

    ``walls`` (4,) positions xlo, xhi, ylo, yhi (m); ``speeds`` (4,) their velocities (m/s).
    """
    xlo, xhi, ylo, yhi = walls
    ax = speeds[0] + (x - xlo) / (xhi - xlo) * (speeds[1] - speeds[0])
    ay = speeds[2] + (y - ylo) / (yhi - ylo) * (speeds[3] - speeds[2])
    return ax, ay


class BodyDamping:
    """Local damping of every body of a LAMMPS instance, as a ``fix external`` callback.

    Parameters
    ----------
    lmp : lammps.lammps
        The instance (its deck defines ``compute clumpcentres`` and the ``fix external``).
    comm : mpi4py communicator
        The ranks sharing ``lmp``.
    alpha : float
        Damping coefficient in [0, 1); may be changed between runs (:attr:`alpha`).
    atom_body : (A,) ndarray of int
        Body id of each atom, by atom id - 1.
    affine : bool
        Damp velocities relative to the walls' affine field instead of the lab frame.
    conserve_momentum : bool
        Take the damping forces' sum back from every disc in proportion to its mass.

    Per step and rank the callback costs a few vectorised passes over the local discs; with
    several ranks, the bodies whose discs are split between ranks have their sums (and their
    owner's centre of mass) added up in one ``Allreduce``.
    """

    def __init__(self, lmp, comm, alpha: float, atom_body: np.ndarray, affine: bool = False,
                 conserve_momentum: bool = False) -> None:
        if not 0.0 <= alpha < 1.0:
            raise ValueError(f"local damping coefficient must lie in [0, 1), got {alpha!r}")
        self.lmp, self.comm, self.alpha, self.affine = lmp, comm, float(alpha), bool(affine)
        self.conserve_momentum = bool(conserve_momentum)
        body = np.asarray(atom_body, dtype=np.int64)
        self.body_ids = np.unique(body)  # (B,)
        self._row_of_body = np.full(int(body.max()) + 1 if body.size else 1, -1, dtype=np.int64)
        self._row_of_body[self.body_ids] = np.arange(len(self.body_ids))
        self._row_of_atom = self._row_of_body[body]  # (A,) row of the atom's body
        self.n_discs = np.bincount(self._row_of_atom, minlength=len(self.body_ids)).astype(np.float64)
        self._lone = self.n_discs == 1  # a lone disc is its own centre of mass
        self.parallel = comm.Get_size() > 1
        self._walls, self._speeds, self._step = np.zeros(4), np.zeros(4), -1

    def wall_state(self) -> dict:
        """The walls' last positions (m), velocities (m/s) and step (JSON-able), for a checkpoint:
        what the compiled plugin keeps in LAMMPS restart files."""
        return {"walls": self._walls.tolist(), "speeds": self._speeds.tolist(), "step": int(self._step)}

    def restore_wall_state(self, state: dict) -> None:
        """Continue from :meth:`wall_state` of a checkpoint."""
        self._walls, self._speeds = (np.array(state["walls"], dtype=np.float64),
                                     np.array(state["speeds"], dtype=np.float64))
        self._step = int(state["step"])

    def attach(self, fix_id: str) -> None:
        """Make this object the callback of the deck's ``fix external`` ``fix_id``."""
        self.lmp.set_fix_external_callback(fix_id, self._callback)

    # ---- the callback, every step ---------------------------------------------------------
    def _centres(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(B, 2) centres of mass of the clumps this rank owns (zeros for the others), m, and the
        (B,) mask of those rows.

        From a ``compute rigid/local`` of its own: LAMMPS keeps a compute's values for the rest of
        the timestep, so one that this callback invokes mid-step must not also serve the
        snapshots (they would read half-step velocities). Positions do not change between the
        callback and the end of a step, so cached centres are never stale.
        """
        centres, owned = np.zeros((n, 2)), np.zeros(n, dtype=bool)
        table = self.lmp.numpy.extract_compute(CENTRE_COMPUTE, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        if table is not None and len(table):
            table = np.asarray(table).reshape(-1, 3)
            rows = self._row_of_body[table[:, 0].astype(np.int64)]
            centres[rows] = table[:, 1:3]
            owned[rows] = True
        return centres, owned

    def _wall_frame(self, step: int) -> tuple[np.ndarray, np.ndarray]:
        """Wall positions now and their velocities over the last step (once per step)."""
        if step != self._step:
            now = np.array([float(self.lmp.extract_variable(w)) for w in WALLS])
            if self._step >= 0:
                self._speeds = (now - self._walls) / ((step - self._step) * float(self.lmp.extract_global("dt")))
            self._walls, self._step = now, step
        return self._walls, self._speeds

    def _callback(self, caller, step, nlocal, tag, x, fext) -> None:
        fext[:] = 0.0
        n = len(self.body_ids)
        if n == 0 or self.alpha == 0.0:
            return
        lmp = self.lmp
        r = self._row_of_atom[np.asarray(tag, dtype=np.int64) - 1]
        f, torque = lmp.numpy.extract_atom("f"), lmp.numpy.extract_atom("torque")
        v, spin = lmp.numpy.extract_atom("v"), lmp.numpy.extract_atom("omega")
        centres, owned = self._centres(n)
        # partial sums over this rank's discs; the moment is summed about the origin and moved to
        # the centre of mass X (which only a clump's owner knows) once the sums are complete:
        #   M = sum_i [(r_i - X) x f_i + tau_i] = sum_i (r_i x f_i + tau_i) - X x F
        # Every disc of a rigid body moves with v_i = V + omega z x (r_i - X) and carries the body's
        # omega (fix rigid/small sets both), so the velocity of the centre of mass is
        #   V = v_i - omega z x r_i + omega z x X,  the same from any disc: its mean is exact.
        fx, fy = f[:nlocal, 0], f[:nlocal, 1]
        xa, ya = x[:, 0], x[:, 1]
        w = spin[:nlocal, 2]
        sums = np.empty((n, 9))
        sums[:, 0] = np.bincount(r, fx, n)
        sums[:, 1] = np.bincount(r, fy, n)
        sums[:, 2] = np.bincount(r, xa * fy - ya * fx + torque[:nlocal, 2], n)
        sums[:, 3] = np.bincount(r, xa, n)  # disc positions: the lever of the shares, a lone disc's centre
        sums[:, 4] = np.bincount(r, ya, n)
        sums[:, 5] = np.bincount(r, v[:nlocal, 0] + w * ya, n)  # v_i - omega z x r_i
        sums[:, 6] = np.bincount(r, v[:nlocal, 1] - w * xa, n)
        sums[:, 7] = np.bincount(r, w, n)
        sums[:, 8] = np.bincount(r, None, n)  # discs of the body on this rank
        if self.parallel:
            sums, centres = self._share_split_bodies(sums, centres, owned)
        count = np.maximum(sums[:, 8], 1.0)
        centres[self._lone] = sums[self._lone, 3:5] / count[self._lone, None]
        com_x, com_y = centres.T
        omega = sums[:, 7] / count
        vx = sums[:, 5] / count - omega * com_y
        vy = sums[:, 6] / count + omega * com_x
        if self.affine:
            ax, ay = affine_velocity(com_x, com_y, *self._wall_frame(int(step)))
            vx, vy = vx - ax, vy - ay
        force_x, force_y = sums[:, 0], sums[:, 1]
        moment = sums[:, 2] - (com_x * force_y - com_y * force_x)
        damp_x = cundall_damping(force_x, vx, self.alpha)
        damp_y = cundall_damping(force_y, vy, self.alpha)
        damp_m = cundall_damping(moment, omega, self.alpha)
        # equal shares of the damping force on the discs; their moment about the centre of mass
        # is (c - X) x F_d with c the mean disc position; disc torques make up the rest
        share_x, share_y = damp_x / self.n_discs, damp_y / self.n_discs
        lever_x = sums[:, 3] / self.n_discs - com_x
        lever_y = sums[:, 4] / self.n_discs - com_y
        torque_share = (damp_m - (lever_x * damp_y - lever_y * damp_x)) / self.n_discs
        fext[:, 0] = share_x[r]
        fext[:, 1] = share_y[r]
        torque[:nlocal, 2] += torque_share[r]
        if self.conserve_momentum:
            mass = lmp.numpy.extract_atom("rmass")[:nlocal]
            local = np.array([fext[:, 0].sum(), fext[:, 1].sum(), mass.sum()])
            total = self.comm.allreduce(local) if self.parallel else local
            if total[2] > 0:
                fext[:, 0] -= total[0] / total[2] * mass
                fext[:, 1] -= total[1] / total[2] * mass

    def _share_split_bodies(self, sums: np.ndarray, centres: np.ndarray,
                            owned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Add up, over the ranks, the sums and the owner's centre of bodies whose discs are split."""
        from mpi4py import MPI

        split = np.flatnonzero((sums[:, 8] > 0) & (sums[:, 8] < self.n_discs))
        rows = np.unique(np.concatenate(self.comm.allgather(split))).astype(np.int64)
        if rows.size == 0:
            return sums, centres
        block = np.hstack([sums[rows], np.where(owned[rows, None], centres[rows], 0.0)])
        total = np.empty_like(block)
        self.comm.Allreduce(block, total, op=MPI.SUM)
        sums, centres = sums.copy(), centres.copy()
        sums[rows], centres[rows] = total[:, :9], total[:, 9:]
        return sums, centres
