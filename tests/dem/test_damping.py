"""Body-level local (Cundall) damping: the law on clumps and lone discs, no locking, no drift, any rank count.

Every case is a free body far from the walls under forces set by ``fix addforce`` (placed
before the damping by :class:`~gsmtools.dem.simulation.Simulation`'s ``forces``), so that
the expected motion is the Cundall law integrated by hand: a body pushed against its
motion decelerates at (1 + alpha) |F| / m, pushed along it accelerates at (1 - alpha) F / m.
"""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gsmtools.dem.damping import cundall_damping
from gsmtools.dem.lammps_env import mpirun, subprocess_env

ALPHA = 0.7
DT = 1e-5
MASS, INERTIA = 0.02, 2e-6  # kg/m, kg m (per metre): a 3-disc clump
DISCS = np.array([[-0.004, -0.002], [0.004, -0.002], [0.0, 0.004]])  # offsets from the centre of mass, m (centroid 0)
CENTRE = np.array([0.05, 0.05])

STATE_SCRIPT = textwrap.dedent('''
    import numpy as np
    from gsmtools.dem.state import AssemblyState


    def clump_state(vx=0.0, omega=0.0, lone_vx=0.0, centre=(0.05, 0.05)):
        """One 3-disc clump (body 1) and one lone disc (body 2), far from the walls of a 0.1 m box."""
        discs = np.array({discs})
        n = len(discs)
        x = np.append(discs[:, 0] + centre[0], 0.08)
        y = np.append(discs[:, 1] + centre[1], 0.02)
        atoms = dict(atom_id=np.arange(1, n + 2), atom_type=np.array([1] * n + [2]), atom_body=np.array([1] * n + [2]),
                     radius=np.full(n + 1, 0.003), x=x, y=y, vx=np.append(np.full(n, vx), lone_vx),
                     vy=np.zeros(n + 1), omega=np.zeros(n + 1), mass=np.append(np.full(n, {mass} / n), 0.01))
        bodies = dict(body_id=np.array([1]), mass=np.array([{mass}]), com_x=np.array([centre[0]]),
                      com_y=np.array([centre[1]]), inertia=np.array([{inertia}]), vx=np.array([vx]), vy=np.zeros(1),
                      omega=np.array([omega]), angle=np.zeros(1))
        return AssemblyState(atoms, bodies, (0.0, 0.1, 0.0, 0.1))


    def simulation(comm, state, workdir, forces, alpha={alpha}):
        from gsmtools.dem.simulation import Physics, Simulation

        physics = Physics(kn_particle=1e6, kn_wall=1e6, kn_ks_ratio=1.25, friction=0.5, wall_friction=0.0,
                          local_damping=alpha, contact_damping_ratio=0.0, timestep={dt}, skin=0.001, servo_steps=10)
        return Simulation(comm, state, physics, workdir, forces=forces)


    def body(sim):
        s = sim.snapshot()
        b = s.bodies
        return dict(x=float(b["com_x"][0]), y=float(b["com_y"][0]), vx=float(b["vx"][0]), vy=float(b["vy"][0]),
                    omega=float(b["omega"][0]), lone_x=float(s.atoms["x"][-1]), lone_vx=float(s.atoms["vx"][-1]))
''').format(discs=DISCS.tolist(), mass=MASS, inertia=INERTIA, alpha=ALPHA, dt=DT)


@pytest.fixture(params=["plugin", "python"])
def implementation(request):
    """The compiled plugin, and the Python fallback: both must give the law."""
    return request.param


def run_case(tmp_path, body: str, implementation: str, ranks: int = 1) -> dict:
    """Run ``body`` (Python using the helpers above, printing a dict) on ``ranks`` MPI ranks; its output (rank 0)."""
    script = tmp_path / "case.py"
    script.write_text("from mpi4py import MPI\ncomm = MPI.COMM_WORLD\n" + STATE_SCRIPT + textwrap.dedent(body))
    cmd = [str(mpirun()), "-np", str(ranks), sys.executable, str(script), str(tmp_path / "work")]
    env = subprocess_env()
    if implementation == "python":
        env["GSMTOOLS_NO_PLUGIN"] = "1"
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    return eval(out.stdout.strip().splitlines()[-1])  # noqa: S307 - our own script's printed dict of floats


def test_cundall_law_signs():
    force = np.array([-3.0, 2.0, 0.0, 1.0])
    velocity = np.array([1.0, 1.0, 1.0, 0.0])
    np.testing.assert_allclose(cundall_damping(force, velocity, 0.7), [-2.1, -1.4, 0.0, 0.0])
    # never adds energy: damping power <= 0 for any force and velocity
    rng = np.random.default_rng(1)
    f, v = rng.normal(size=1000), rng.normal(size=1000)
    assert np.all(cundall_damping(f, v, 0.7) * v <= 0)


TRANSLATION = '''
import sys
from pathlib import Path
work = Path(sys.argv[1])
# each of the 3 discs pushed by -1 N/m along x (net -3 N/m, no moment: the discs' centroid is the centre of mass);
# the lone disc pushed by -0.2 N/m
forces = "fix push all addforce v_fx 0.0 0.0\\nvariable fx atom -1.0*(type==1)-0.2*(type==2)"
sim = simulation(comm, clump_state(vx=1.0, lone_vx=1.0), work, forces)
start = body(sim)
sim.run(100)
end = body(sim)
if comm.Get_rank() == 0:
    print(dict(start=start, end=end, how=sim.body_damping))
'''


@pytest.mark.parametrize("ranks", [1, 2])
def test_a_clump_pushed_against_its_motion_decelerates_by_the_cundall_law(tmp_path, ranks, implementation):
    # on 2 ranks the clump straddles the cut between the ranks' sub-domains
    out = run_case(tmp_path, TRANSLATION, implementation, ranks)
    assert out["how"] == implementation
    steps = 100 + 10  # the set-up's interval at rest (servo_steps) and this run
    dv_clump = -(1 + ALPHA) * 3.0 / MASS * steps * DT
    dv_lone = -(1 + ALPHA) * 0.2 / 0.01 * steps * DT
    assert out["start"]["vx"] == pytest.approx(1.0 - (1 + ALPHA) * 3.0 / MASS * 10 * DT, rel=1e-9)
    assert out["end"]["vx"] == pytest.approx(1.0 + dv_clump, rel=1e-9)
    assert out["end"]["lone_vx"] == pytest.approx(1.0 + dv_lone, rel=1e-9)
    assert abs(out["end"]["omega"]) < 1e-9 and abs(out["end"]["vy"]) < 1e-12


REVERSAL = '''
import sys
from pathlib import Path
work = Path(sys.argv[1])
forces = "fix push all addforce v_fx 0.0 0.0\\nvariable fx atom -1.0*(type==1)"
sim = simulation(comm, clump_state(vx=0.1), work, forces)
v = []
for _ in range(60):
    sim.run(10)
    v.append(body(sim)["vx"])
if comm.Get_rank() == 0:
    print(dict(v=v))
'''


def test_a_clump_that_turns_back_accelerates_at_the_reduced_rate(tmp_path, implementation):
    v = np.array(run_case(tmp_path, REVERSAL, implementation)["v"])
    dv = np.diff(v) / (10 * DT)
    slowing, returning = dv[v[1:] > 1e-4], dv[v[:-1] < -1e-4]
    assert slowing.size and returning.size
    np.testing.assert_allclose(slowing, -(1 + ALPHA) * 3.0 / MASS, rtol=1e-7)
    np.testing.assert_allclose(returning, -(1 - ALPHA) * 3.0 / MASS, rtol=1e-7)


BALANCED = '''
import sys
from pathlib import Path
work = Path(sys.argv[1])
# disc 1 pushed by +P, disc 2 by -P along x (they lie on one line parallel to x): no net force, no
# moment. Disc-by-disc damping would oppose each disc's velocity with 0.7 P and hold the body
# as by static friction; the body law sees a zero net force.
P = 50.0
out = {}
for case, extra, vx in (("rest", 0.0, 0.0), ("pushed", 0.1, 1e-3)):
    forces = f"fix push all addforce v_fx 0.0 0.0\\nvariable fx atom {P}*(id==1)-{P}*(id==2)+{extra}*(type==1)"
    sim = simulation(comm, clump_state(vx=vx), work / case, forces)
    start = body(sim)
    sim.run(200)
    out[case] = dict(start=start, end=body(sim))
    sim.close()
if comm.Get_rank() == 0:
    print(out)
'''


def test_balanced_forces_neither_lock_nor_move_a_clump(tmp_path, implementation):
    out = run_case(tmp_path, BALANCED, implementation)
    rest, pushed = out["rest"], out["pushed"]
    # at rest under balanced forces: stays exactly where it is, no drift, no spin
    assert rest["end"]["x"] == rest["start"]["x"] and rest["end"]["y"] == rest["start"]["y"]
    assert rest["end"]["vx"] == 0.0 and rest["end"]["omega"] == 0.0
    # the same balanced pair plus a small net push along the motion: the body accelerates at
    # (1 - alpha) F / m as if the large internal pair were not there (no locking)
    expected = (1 - ALPHA) * 0.3 / MASS * 200 * DT
    assert pushed["end"]["vx"] - pushed["start"]["vx"] == pytest.approx(expected, rel=1e-7)


SPIN = '''
import sys
from pathlib import Path
work = Path(sys.argv[1])
# a couple against the spin: +F_y on disc 2 (x = +4 mm) and -F_y on disc 1 (x = -4 mm): moment 2 F 0.004
forces = "fix push all addforce 0.0 v_fy 0.0\\nvariable fy atom -1.0*(id==2)+1.0*(id==1)"
sim = simulation(comm, clump_state(omega=5.0), work, forces)
start = body(sim)
sim.run(50)
end = body(sim)
if comm.Get_rank() == 0:
    print(dict(start=start, end=end))
'''


@pytest.mark.parametrize("ranks", [1, 2])
def test_a_spinning_clump_under_an_opposing_couple_spins_down_by_the_cundall_law(tmp_path, ranks, implementation):
    out = run_case(tmp_path, SPIN, implementation, ranks)
    moment = -2 * 1.0 * 0.004  # N m/m, against omega > 0 (the arm changes by < 1e-3 rad of rotation)
    expected = (1 + ALPHA) * moment / INERTIA * 50 * DT
    assert out["end"]["omega"] - out["start"]["omega"] == pytest.approx(expected, rel=1e-3)
    assert abs(out["end"]["vx"]) < 1e-9 and abs(out["end"]["vy"]) < 1e-9  # a pure couple does not move the centre


COLLISIONS = '''
import sys
import numpy as np
from pathlib import Path
from gsmtools.dem.simulation import Physics, Simulation
from gsmtools.dem.state import AssemblyState
work = Path(sys.argv[1])
# head-on collisions, no friction, no local damping, dashpots of ratio 0.3: a light pair of lone
# discs (2 and 5 g/m), a heavy pair (50 and 80 g/m, the lone disc of clump_state and one more),
# and a lone disc of 2 g/m against the xlo wall; the clump rests apart
state = clump_state()
a = {k: v.copy() for k, v in state.atoms.items()}
n = len(a["x"])
extra = dict(atom_id=np.arange(n + 1, n + 5), atom_type=np.full(4, 2), atom_body=np.arange(3, 7),
             radius=np.full(4, 0.003), x=np.array([0.04, 0.047, 0.0035, 0.087]), y=np.array([0.03, 0.03, 0.09, 0.02]),
             vx=np.array([0.2, -0.2, -0.2, -0.2]), vy=np.zeros(4), omega=np.zeros(4),
             mass=np.array([0.002, 0.005, 0.002, 0.08]))
a["x"][-1], a["vx"][-1], a["mass"][-1] = 0.08, 0.2, 0.05  # the heavy pair: atoms n and n + 4, 7 mm apart
atoms = {k: np.concatenate([a[k], extra[k]]) for k in a}
state = AssemblyState(atoms, state.bodies, state.walls)
physics = Physics(kn_particle=1e5, kn_wall=1e5, kn_ks_ratio=1.25, friction=0.0, wall_friction=0.0,
                  local_damping=0.0, contact_damping_ratio=0.3, timestep=2e-6, skin=0.001, servo_steps=10)
with Simulation(comm, state, physics, work) as sim:
    sim.run(5000)
    s = sim.snapshot()
if comm.Get_rank() == 0:
    v = s.atoms["vx"]
    print(dict(light=float((v[n + 1] - v[n]) / 0.4), heavy=float((v[n + 3] - v[n - 1]) / 0.4),
               wall=float(v[n + 2] / 0.2)))
'''


def test_viscous_contacts_have_one_damping_ratio_whatever_the_masses(tmp_path):
    """Restitution exp(-pi zeta / sqrt(1 - zeta^2)) for light and heavy pairs and at a wall alike."""
    out = run_case(tmp_path, COLLISIONS, "plugin")
    e = np.exp(-np.pi * 0.3 / np.sqrt(1 - 0.09))
    for case in ("light", "heavy", "wall"):
        assert out[case] == pytest.approx(e, rel=0.02), case


AFFINE = '''
import sys
from pathlib import Path
from gsmtools.dem.simulation import Physics, Simulation
work = Path(sys.argv[1])
# the x walls (at 0 and 0.1 m) move apart at 1 m/s each: the affine field is +0.5 m/s at x = 0.075 m,
# where the lone disc rests; it is pushed by +0.2 N/m. In the affine frame it moves at -0.5 m/s,
# against the push: it speeds up at (1 + alpha) F / m; in the lab frame it moves along the push: (1 - alpha).
out = {}
for frame in (False, True):
    state = clump_state(centre=(0.05, 0.08))
    state.atoms["x"][-1] = 0.075
    physics = Physics(kn_particle=1e6, kn_wall=1e6, kn_ks_ratio=1.25, friction=0.5, wall_friction=0.0,
                      local_damping=0.7, contact_damping_ratio=0.0, timestep=1e-5, skin=0.001, servo_steps=10,
                      local_damping_affine=frame)
    forces = "fix push all addforce v_fx 0.0 0.0\\nvariable fx atom 0.2*(type==2)"
    sim = Simulation(comm, state, physics, work / str(frame), forces=forces)
    sim.set_wall_velocities(np.array([-1.0, 1.0, 0.0, 0.0]))
    start = body(sim)["lone_vx"]
    sim.run(100)
    out["affine" if frame else "lab"] = body(sim)["lone_vx"] - start
    sim.close()
if comm.Get_rank() == 0:
    print(out)
'''


def test_in_the_affine_frame_the_damping_opposes_motion_relative_to_the_walls_deformation(tmp_path, implementation):
    out = run_case(tmp_path, AFFINE, implementation)
    free = 0.2 / 0.01 * 100 * 1e-5  # F / m over 100 steps, m/s
    assert out["lab"] == pytest.approx((1 - ALPHA) * free, rel=0.02)
    assert out["affine"] == pytest.approx((1 + ALPHA) * free, rel=0.02)


SWITCH = '''
import sys
from pathlib import Path
# the clump and a chain of lone discs pressed together across the cut between the two ranks
state = clump_state()
n = 8
chain = dict(atom_id=np.arange(5, 5 + n), atom_type=np.full(n, 2), atom_body=np.arange(3, 3 + n),
             radius=np.full(n, 0.003), x=0.025 + 0.0058 * np.arange(n), y=np.full(n, 0.03),
             vx=np.zeros(n), vy=np.zeros(n), omega=np.zeros(n), mass=np.full(n, 0.01))
for key, values in chain.items():
    state.atoms[key] = np.append(state.atoms[key], values)
sim = simulation(comm, state, Path(sys.argv[1]), forces="")
before = sim.contacts()
sim.set_damping(0.7, 0.3)  # a new pair law and wall law, and the balance: both wait for the next run
sim.rebalance()
after = sim.contacts()
sim.run(0)
if comm.Get_rank() == 0:
    print(dict(pairs=len(before["fn"]), same=bool(np.array_equal(before["atom1"], after["atom1"])
               and np.allclose(before["fn"], after["fn"], rtol=1e-12, atol=0.0)),
               fn=float(before["fn"].min())))
'''


def test_contacts_read_between_a_damping_switch_and_the_next_run_are_those_of_the_last_run(tmp_path):
    """A replaced pair law or a new decomposition is set up only by a run: read in between, compute
    pair/local walked freed neighbour lists (garbage forces, a segfault in one 2-rank packing of six)."""
    out = run_case(tmp_path, SWITCH, "plugin", ranks=2)
    assert out["pairs"] == 7 and out["fn"] > 0
    assert out["same"]


CONSERVED = '''
import sys
from pathlib import Path
from gsmtools.dem.simulation import Physics, Simulation
work = Path(sys.argv[1])
# the TRANSLATION case (clump pushed by -3 N/m, lone disc by -0.2 N/m, both moving at +1 m/s) with the
# damping's net force taken back from the discs in proportion to their mass
forces = "fix push all addforce v_fx 0.0 0.0\\nvariable fx atom -1.0*(type==1)-0.2*(type==2)"
physics = Physics(kn_particle=1e6, kn_wall=1e6, kn_ks_ratio=1.25, friction=0.5, wall_friction=0.0,
                  local_damping=0.7, contact_damping_ratio=0.0, timestep=1e-5, skin=0.001, servo_steps=10,
                  local_damping_conserves_momentum=True)
sim = Simulation(comm, clump_state(vx=1.0, lone_vx=1.0), physics, work, forces=forces)
start = body(sim)
sim.run(100)
end = body(sim)
if comm.Get_rank() == 0:
    print(dict(start=start, end=end))
'''


@pytest.mark.parametrize("ranks", [1, 2])
def test_conserving_momentum_the_damping_exerts_no_net_force_and_still_damps_relative_motion(tmp_path, ranks,
                                                                                              implementation):
    """The damping forces (-2.1 N/m on the clump, -0.14 on the disc) are taken back as a uniform
    acceleration, 2.24 N/m over the 0.03 kg/m of both: the momentum changes by the pushes alone."""
    out = run_case(tmp_path, CONSERVED, implementation, ranks)
    t = 100 * DT
    taken_back = (ALPHA * 3.0 + ALPHA * 0.2) / (MASS + 0.01)  # m/s^2
    dv_clump = (-3.0 - ALPHA * 3.0 + MASS * taken_back) / MASS * t
    dv_lone = (-0.2 - ALPHA * 0.2 + 0.01 * taken_back) / 0.01 * t
    assert out["end"]["vx"] - out["start"]["vx"] == pytest.approx(dv_clump, rel=1e-9)
    assert out["end"]["lone_vx"] - out["start"]["lone_vx"] == pytest.approx(dv_lone, rel=1e-9)
    momentum = MASS * (out["end"]["vx"] - out["start"]["vx"]) + 0.01 * (out["end"]["lone_vx"] - out["start"]["lone_vx"])
    assert momentum == pytest.approx(-3.2 * t, rel=1e-9)  # the pushes' impulse, nothing from the damping
    # their motion relative to each other is damped exactly as without (a uniform acceleration drops out)
    relative = out["end"]["vx"] - out["start"]["vx"] - (out["end"]["lone_vx"] - out["start"]["lone_vx"])
    assert relative == pytest.approx(-(1 + ALPHA) * (3.0 / MASS - 0.2 / 0.01) * t, rel=1e-9)
