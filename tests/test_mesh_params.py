"""Issue 15, study parameters of the mesh stiffness and the TE harmonics."""

import pytest

import geardyn as gd
from geardyn import MeshStiffness, ParameterError
from geardyn.study import params as P


def test_stiffness_parameters_apply():
    s = gd.preset("mesh-3dof-rectangular")
    for name, value, want in [
        ("stiffness_amplitude", 0.3, MeshStiffness.rectangular(1.6, 0.3)),
        ("contact_ratio", 1.3, MeshStiffness.rectangular(1.3, 0.2)),
        ("stiffness_phase", 0.25, MeshStiffness.rectangular(1.6, 0.2, 0.25)),
    ]:
        assert name in P.allowed_parameters()
        got, w, wT = P.apply(s, 1.0, None, name, value)
        assert got.mesh_stiffness == want and (w, wT) == (1.0, None)
        assert got.Fm == s.Fm and got.kappa11 == s.kappa11
    f = gd.preset("mesh-3dof-fourier").replace(
        mesh_stiffness=MeshStiffness.fourier([0.1, 0.02], [0.0, 0.5]))
    got = P.apply(f, 1.0, None, "stiffness_amplitude", 0.2)[0].mesh_stiffness
    assert got == MeshStiffness.fourier([0.2, 0.02], [0.0, 0.5])
    got = P.apply(f, 1.0, None, "stiffness_phase", 1.0)[0].mesh_stiffness
    assert got == MeshStiffness.fourier([0.1, 0.02], [1.0, 0.5])


def test_te_harmonic_parameters_apply():
    s = gd.preset("fig17")
    got = P.apply(s, 1.0, None, "Fah3", 0.01)[0]
    assert got.Fah == (s.Fah, 0.0, 0.01)
    got2 = P.apply(got.replace(phi_h=(0.0, 0.1, 0.2)), 1.0, None, "Fah2", 0.02)[0]
    assert got2.Fah == (s.Fah, 0.02, 0.01) and got2.phi_h == (0.0, 0.1, 0.2)


@pytest.mark.parametrize(
    "system, name, value, match",
    [
        ("fig17", "stiffness_amplitude", 0.1, r"cannot vary `stiffness_amplitude`: the system "
                                               r"has no `mesh_stiffness`"),
        ("mesh-3dof-fourier", "contact_ratio", 1.5, r"cannot vary `contact_ratio`: .*Fourier"),
        ("mesh-3dof-rectangular", "contact_ratio", 2.5, r"`contact_ratio` = 2.5: `contact_ratio` "
                                                        r"must be in \[1.001, 1.999\]"),
        ("mesh-3dof-rectangular", "stiffness_amplitude", -0.1,
         r"`stiffness_amplitude` = -0.1: `amplitude` must be >= 0"),
        ("mesh-3dof-fourier", "stiffness_amplitude", 1.5, r"`stiffness_amplitude` = 1.5: "),
        ("fig17", "Fah2", -1.0, r"`Fah2` must be >= 0"),
    ],
)
def test_messages(system, name, value, match):
    with pytest.raises(ParameterError, match=match):
        P.apply(gd.preset(system), 1.0, None, name, value)


def test_a_sweep_over_the_amplitude_varies_the_stiffness():
    s = gd.preset("mesh-sdof-rectangular")
    sw = gd.sweep(s, omega=1.2, stiffness_amplitude=[0.0, 0.2, 0.4], direction="up",
                  transient=4, periods=2, tangent=False, classify=False, progress=False,
                  workers=1)  # fmt: skip
    assert [x.mesh_stiffness.amplitude for x in sw.systems] == [0.0, 0.2, 0.4]
    assert bool(sw.ok.all())
