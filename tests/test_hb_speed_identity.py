"""The HB branch of issue 28 is unchanged by the speed work (a correctness test, no timing).

The SDOF gear pair of the issue (``preset("mesh-sdof-rectangular")`` with a constant mesh
stiffness), H = 15, followed in omega from 0.6 to 1.6 with ``max_step=0.01``, stability and
fold location on. The literals below were printed from that branch computed by the code
*before* issue 28 (commit bbc7985: Python crossing search, dR/domega by central
differences of two extra AFT passes): the omega values and half peak-to-peak amplitudes
``p_a`` at every 8th point and the last, the two located folds, the number of points and
of unstable points, and the largest Floquet multiplier modulus. The faster code changes
them by < 5e-13 (the exact dR/domega moves the tangent, hence each point, at round-off);
the test allows 1e-9.
"""

import numpy as np
import pytest

import geardyn

IDX = [0, 8, 16, 24, 32, 40, 48, 56, 64, 72, 80, 88, 96, 104, 112, 120, 128, 136, 144, 152,
       160, 168, 176, 184, 187]  # fmt: skip
OMEGA = [0.6, 0.6786720228400208, 0.7551756145567099, 0.8244372976531043, 0.8034622172565365,
         0.7650416604434914, 0.735360396583016, 0.7166148192241921, 0.7084853434380511,
         0.7104888092539066, 0.7227353107967177, 0.7459908092756581, 0.7812352743531034,
         0.82871111811827, 0.8870541571230507, 0.9535817023981616, 1.0254923261076074,
         1.1006706718818744, 1.177767001732065, 1.255980822968505, 1.3348446415857815,
         1.4140475393725245, 1.4935050304494886, 1.5732246728707713, 1.6]  # fmt: skip
P_A = [0.028002212607917576, 0.04236087362321217, 0.06535601937163582, 0.1039647683661919,
       0.1679576715967645, 0.21960993326611522, 0.2638889961349177, 0.29880064636489895,
       0.32256212775339743, 0.3342497417859717, 0.3335569275971297, 0.32088687146248707,
       0.29788342007254626, 0.26793516560807745, 0.23562550203236515, 0.2049673929205637,
       0.17814054187638778, 0.15568660700163162, 0.1372596654068926, 0.12219958911265122,
       0.10978851497159897, 0.09903732742118754, 0.08997176712206556, 0.0834243194851585,
       0.08162309239885546]  # fmt: skip
FOLDS = [0.8284639935029947, 0.7080314390971068]  # in the order found along the branch
N_POINTS, N_UNSTABLE, MAX_MU = 188, 41, 1.9975677824632148


@pytest.fixture(scope="module")
def branch():
    s = geardyn.preset("mesh-sdof-rectangular").replace(mesh_stiffness=None)
    return geardyn.continue_branch(geardyn.solve_hb(s, 0.6, harmonics=15), "omega", 1.6,
                                   max_step=0.01)  # fmt: skip


def test_branch_points_and_amplitudes(branch):
    assert len(branch.values) == N_POINTS
    np.testing.assert_allclose(branch.values[IDX], OMEGA, rtol=0, atol=1e-9)
    np.testing.assert_allclose(branch.measures["p_a"][IDX], P_A, rtol=0, atol=1e-9)


def test_folds(branch):
    folds = [b.value for b in branch.bifurcations if b.kind == "fold"]
    assert [b.kind for b in branch.bifurcations] == ["fold", "fold"]
    np.testing.assert_allclose(folds, FOLDS, rtol=0, atol=1e-9)


def test_stability(branch):
    assert int((~branch.stable).sum()) == N_UNSTABLE
    assert abs(float(np.abs(branch.multipliers).max()) - MAX_MU) < 1e-9
