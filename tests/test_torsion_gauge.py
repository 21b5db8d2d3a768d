"""The torsion gauge's strain radius of a rectangle against an independent solution of
Saint-Venant torsion (Prandtl stress function by finite differences) and textbook values."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from flexarm.robot.description import rectangle_shear_radius


def prandtl_max_shear(a: float, c: float, n: int = 80) -> float:
    """gamma_max / theta' [m] from lap(phi) = -2 on [0, a] x [0, c], phi = 0 on the edge
    (shear strains are the stress function's gradient); the largest surface gradient by a
    second-order one-sided difference at the middle of the long side."""
    nx, ny = int(round(n * a / c)), n
    hx, hy = a / nx, c / ny
    ix, iy = nx - 1, ny - 1
    Lx = sp.diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(ix, ix)) / hx**2
    Ly = sp.diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(iy, iy)) / hy**2
    L = sp.kron(sp.identity(iy), Lx) + sp.kron(Ly, sp.identity(ix))
    phi = spla.spsolve(L.tocsc(), -2.0 * np.ones(ix * iy)).reshape(iy, ix)
    col = phi[:, ix // 2]  # along the short side at the middle of the long one
    return float((4 * col[0] - col[1]) / (2 * hy))  # phi(0) = 0, one-sided O(h^2)


@pytest.mark.parametrize("ratio", [1.0, 2.94, 6.0])
def test_rectangle_shear_radius_matches_the_stress_function(ratio):
    c = 1.0
    ref = prandtl_max_shear(ratio * c, c)
    assert rectangle_shear_radius(ratio * c, c) == pytest.approx(ref, rel=2e-3)


def test_rectangle_shear_radius_textbook_limits():
    # square: tau_max = T / (0.208 a^3) with J = 0.1406 a^4 (Timoshenko & Goodier table)
    assert rectangle_shear_radius(1.0, 1.0) == pytest.approx(0.1406 / 0.208, rel=2e-3)
    # thin strip: gamma = c theta' (the full thickness, not half of it)
    assert rectangle_shear_radius(50.0, 1.0) == pytest.approx(1.0, rel=1e-9)


def test_gifu_torsion_gauges_read_the_long_face_strain():
    from flexarm.dynamics import load_model

    m = load_model("gifu-3dof")
    for link in m.built.links:
        if link.modes_tors is None:
            continue
        r = link.props["r_tors"]
        h, b = link.props["h_in"], link.props["h_out"]
        assert r == pytest.approx(prandtl_max_shear(max(h, b), min(h, b)), rel=2e-3)
        assert r > 0.8 * min(h, b)  # the long face's strain: close to the full thickness
