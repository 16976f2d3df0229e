"""Structure of agglomerates (pyhybrid.structure) against hand-built agglomerates
whose values are known in closed form: a monomer, lines, a regular tetrahedron and simple
cubic lattice blocks."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid import structure as st

R2 = 3.0 / 20.0  # (3/5) R^2 with R = 1/2: each sphere's own share of r_g^2


def line(m: int, spacing: float = 1.0) -> np.ndarray:
    return np.column_stack([spacing * np.arange(m), np.zeros(m), np.zeros(m)])


def tetrahedron() -> np.ndarray:
    """Regular tetrahedron of edge 1 (centroid distance sqrt(3/8))."""
    return np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / (2 * math.sqrt(2))


def block(n: int, spacing: float = 1.0) -> np.ndarray:
    g = np.arange(n) * spacing
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)


def nacl_signs(n: int) -> np.ndarray:
    """Alternating signs (-1)^(i+j+k) on an n^3 block (rock-salt order)."""
    i = np.indices((n, n, n)).sum(axis=0).ravel()
    return np.where(i % 2 == 0, 1.0, -1.0)


def alternating(m: int) -> np.ndarray:
    return np.where(np.arange(m) % 2 == 0, 1.0, -1.0)


def test_monomer():
    x = np.zeros((1, 3))
    assert st.gyration_radius(x) == pytest.approx(math.sqrt(R2), rel=1e-15)
    assert st.gyration_radius(x, spheres=False) == 0.0
    assert st.characteristic_radius(x) == pytest.approx(0.5, rel=1e-15)
    assert st.filling_factor(x) == pytest.approx(1.0, rel=1e-14)
    assert st.coordination_number(x) == 0.0
    assert st.coulomb_binding_energy(x, [1.0]) == 0.0


@pytest.mark.parametrize("m, e_bind", [(2, 1.0), (3, 1.5), (4, 7.0 / 3.0)])
def test_line(m, e_bind):
    """Centres 0, 1, ..., M-1: mean |x|^2 = (M^2 - 1)/12, M - 1 contacts; alternating
    charges bind with sum_r (M - r) (-1)^(r+1) / r."""
    x = line(m)
    rg2 = (m * m - 1) / 12.0
    assert st.gyration_radius(x) ** 2 == pytest.approx(rg2 + R2, rel=1e-14)
    assert st.gyration_radius(x, spheres=False) ** 2 == pytest.approx(rg2, rel=1e-14)
    phi = m / 8.0 / (5.0 / 3.0 * (rg2 + R2)) ** 1.5
    assert st.filling_factor(x) == pytest.approx(phi, rel=1e-13)
    assert st.coordination_number(x) == pytest.approx(2.0 * (m - 1) / m, rel=1e-15)
    q = 1.1
    assert st.coulomb_binding_energy(x, q * alternating(m)) == pytest.approx(q * q * e_bind,
                                                                            rel=1e-14)
    # like charges repel: dispersing them releases energy
    assert st.coulomb_binding_energy(x, np.ones(m)) < 0


def test_tetrahedron():
    x = tetrahedron()
    assert np.allclose(np.linalg.norm(x[:, None] - x[None], axis=-1)[np.triu_indices(4, 1)], 1.0)
    assert st.gyration_radius(x) ** 2 == pytest.approx(3.0 / 8.0 + R2, rel=1e-14)  # 21/40
    assert st.characteristic_radius(x) ** 2 == pytest.approx(7.0 / 8.0, rel=1e-14)
    assert st.filling_factor(x) == pytest.approx(0.5 * (8.0 / 7.0) ** 1.5, rel=1e-13)
    assert st.coordination_number(x) == 3.0
    # two + and two -: four attracting edges, two repelling ones
    assert st.coulomb_binding_energy(x, [1, 1, -1, -1]) == pytest.approx(2.0, rel=1e-14)
    assert st.coulomb_binding_energy(x, [1, 1, 1, 1]) == pytest.approx(-6.0, rel=1e-14)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_cubic_block(n):
    """n^3 sites of spacing 1: mean |x|^2 = 3 (n^2 - 1)/12, 3 n^2 (n - 1) contacts."""
    x = block(n)
    m = n**3
    rg2 = (n * n - 1) / 4.0
    assert st.gyration_radius(x) ** 2 == pytest.approx(rg2 + R2, rel=1e-13)
    assert st.filling_factor(x) == pytest.approx(m / 8.0 / (5.0 / 3.0 * (rg2 + R2)) ** 1.5,
                                                 rel=1e-12)  # fmt: skip
    assert st.coordination_number(x) == pytest.approx(6.0 * (n - 1) / n, rel=1e-15)


def test_rock_salt_cube_binding_energy():
    """2 x 2 x 2 rock salt: 12 unlike edges at 1, 12 like face diagonals at sqrt 2, 4 unlike
    body diagonals at sqrt 3."""
    want = 12.0 - 12.0 / math.sqrt(2.0) + 4.0 / math.sqrt(3.0)
    q = 0.9
    assert st.coulomb_binding_energy(block(2), q * nacl_signs(2)) == pytest.approx(q * q * want,
                                                                                  rel=1e-14)


def test_values_do_not_depend_on_position_or_orientation():
    x = block(3)
    rot = ph.random_rotation(np.random.default_rng(4))
    y = x @ rot.T + np.array([10.0, -3.0, 7.5])
    s = nacl_signs(3)
    for f in (st.gyration_radius, st.filling_factor, st.coordination_number):
        assert f(y) == pytest.approx(f(x), rel=1e-12)
    assert st.coulomb_binding_energy(y, s) == pytest.approx(st.coulomb_binding_energy(x, s),
                                                            rel=1e-12)


def test_agglomerate_structure_uses_its_contacts():
    """An agglomerate of slightly overlapping spheres (its contact list made from the
    geometry) gives the lattice values; a contact list is counted per distinct pair."""
    gap = 1.0 - 1e-4
    agg = ph.Agglomerate(block(2, gap), nacl_signs(2), 1.0)
    s = st.agglomerate_structure(agg)
    assert s.size == 8 and s.coordination_number == 3.0
    assert s.gyration_radius ** 2 == pytest.approx(0.75 * gap**2 + R2, rel=1e-12)
    assert s.binding_energy == pytest.approx(st.coulomb_binding_energy(block(2, gap),
                                                                       nacl_signs(2)))  # fmt: skip
    assert st.coordination_number(line(3), [[0, 1], [1, 0], [1, 2]]) == pytest.approx(4.0 / 3.0)
    table = st.structure_table([ph.monomer(1.0), agg])
    assert table["size"].tolist() == [1, 8]
    assert table["filling_factor"].iloc[0] == pytest.approx(1.0)
    assert list(table.columns) == ["size", "gyration_radius", "characteristic_radius",
                                   "filling_factor", "coordination_number", "binding_energy"]


def test_fractal_dimension_of_exact_power_laws():
    r = np.geomspace(1.0, 30.0, 12)
    exact = st.fractal_dimension(3.0 * r**2.3, r, m_min=1)
    assert exact.d_f == pytest.approx(2.3, rel=1e-12) and exact.k_f == pytest.approx(3.0)
    assert exact.n == 12 and exact.d_f_err < 1e-10
    noisy = st.fractal_dimension(3.0 * r**2.3 * np.exp(0.1 * np.sin(7 * r)), r, m_min=1)
    assert 0.005 < noisy.d_f_err < 0.1 and abs(noisy.d_f - 2.3) < 3 * noisy.d_f_err


def test_fractal_dimension_of_lines_and_blocks():
    """Lines are one-dimensional, lattice blocks three-dimensional: with the centres-only
    r_g, r_g^2 + 1/12 = M^2/12 for a line and r_g^2 + 1/4 = n^2/4 for an n^3 block, exact
    power laws of M."""
    sizes = np.arange(2, 60, 7)
    rg = np.array([st.gyration_radius(line(m), spheres=False) for m in sizes])
    fit = st.fractal_dimension(sizes, np.sqrt(rg**2 + 1 / 12))
    assert fit.d_f == pytest.approx(1.0, rel=1e-12) and fit.k_f == pytest.approx(math.sqrt(12))
    ns = np.arange(2, 7)
    rg = np.array([st.gyration_radius(block(n), spheres=False) for n in ns])
    fit = st.fractal_dimension(ns**3, np.sqrt(rg**2 + 0.25))
    assert fit.d_f == pytest.approx(3.0, rel=1e-12) and fit.k_f == pytest.approx(8.0)
    # the raw r_g of small blocks gives a smaller slope (finite-size term)
    assert 2.5 < st.fractal_dimension(ns**3, rg).d_f < 3.0
    # monomers are left out by default
    assert st.fractal_dimension([1, *ns**3], [0.4, *rg]).n == ns.size


def test_bad_input():
    with pytest.raises(ValueError, match="shape"):
        st.gyration_radius(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="finite"):
        st.filling_factor([[0.0, 0.0, np.nan]])
    with pytest.raises(ValueError, match="charges"):
        st.coulomb_binding_energy(line(3), [1.0, -1.0])
    with pytest.raises(ValueError, match="share a position"):
        st.coulomb_binding_energy(np.zeros((2, 3)), [1.0, -1.0])
    with pytest.raises(ValueError, match="contacts"):
        st.coordination_number(line(3), [[0, 3]])
    with pytest.raises(ValueError, match="distinct"):
        st.fractal_dimension([2, 4], [1.0, 1.0])


# --------------------------------------------------------------------------------------------
# the structure stored with every snapshot of a population file (format version 3)
# --------------------------------------------------------------------------------------------


def _population(tmp_path, q: float = 1.0):
    cfg = ph.KMCConfig(backend="merge", kernel="constant", constant_kernel=2000.0, n_dimers=10,
                       t_end_yr=0.05, charges=[q], populations=1, output_times_yr=[0.0, 0.05],
                       seed=5, checkpoint_every_collisions=0,
                       checkpoint_every_seconds=0)  # fmt: skip
    out = tmp_path / "pop~0.h5"
    ph.evolve(cfg, q, 0, out)
    return ph.read_population(out)


def test_snapshot_structure_of_the_initial_dimers(tmp_path):
    """At t = 0 every agglomerate is a dimer of a +q and a -q sphere at the centre distance
    d - xi_eq (physics.md section 2)."""
    q = 1.1
    rec = _population(tmp_path, q)
    first = rec.snapshot_structure[0]
    assert first["size"].tolist() == [2] * 10
    r = 1.0 - ph.static_overlap(q)
    rg = math.sqrt((r / 2) ** 2 + 0.15)
    assert np.allclose(first["gyration_radius"], rg, rtol=1e-12)
    assert np.allclose(first["filling_factor"], 2 / 8 / (math.sqrt(5 / 3) * rg) ** 3, rtol=1e-12)
    assert np.allclose(first["coordination_number"], 1.0)
    assert np.allclose(first["binding_energy"], q * q / r, rtol=1e-12)


def test_last_snapshot_is_the_structure_of_the_final_state(tmp_path):
    rec = _population(tmp_path)
    last = rec.snapshot_structure[-1]
    assert rec.snapshot_times_yr[-1] == rec.end_time_yr  # the output time t_end is recorded
    assert last["size"].tolist() == rec.snapshots[-1].tolist()
    want = st.structure_table(rec.final_state())
    for name in st.SNAPSHOT_COLUMNS:
        assert np.array_equal(last[name].to_numpy(), want[name].to_numpy()), name


def test_files_without_snapshot_structure_are_read(tmp_path):
    rec = _population(tmp_path)
    with h5py.File(rec.path, "r+") as f:
        for name in st.SNAPSHOT_COLUMNS:
            del f[f"snapshots/structure_{name}"]
        f.attrs["format_version"] = 2
    old = ph.read_population(rec.path)
    assert old.snapshot_structure is None
    assert [s.tolist() for s in old.snapshots] == [s.tolist() for s in rec.snapshots]


# --------------------------------------------------------------------------------------------
# the workflow stage (pyhybrid.analysis.structure)
# --------------------------------------------------------------------------------------------


def test_population_structure_pools_every_output_time(tmp_path):
    from pyhybrid.analysis.structure import STRUCTURE_COLUMNS, population_structure

    rec = _population(tmp_path)
    table = population_structure([rec.path])
    assert list(table.columns) == list(STRUCTURE_COLUMNS)
    assert len(table) == sum(len(s) for s in rec.snapshots)
    assert sorted(set(table["time_yr"])) == rec.snapshot_times_yr.tolist()
    assert np.allclose(table["characteristic_radius"] ** 2, 5 / 3 * table["gyration_radius"] ** 2)
    last = table[table["time_yr"] == rec.end_time_yr]
    assert np.array_equal(last["size"].to_numpy(), rec.snapshots[-1])
    # a file without stored structure contributes its final state at the end time
    with h5py.File(rec.path, "r+") as f:
        for name in st.SNAPSHOT_COLUMNS:
            del f[f"snapshots/structure_{name}"]
    old = population_structure([rec.path])
    assert set(old["time_yr"]) == {rec.end_time_yr}
    assert np.array_equal(old["gyration_radius"].to_numpy(), last["gyration_radius"].to_numpy())
    with pytest.raises(ValueError, match="at least one"):
        population_structure([])


def test_fractal_fits_recover_an_exact_power_law():
    import pandas as pd

    from pyhybrid.analysis.structure import fractal_fits

    sizes = np.array([2, 3, 4, 6, 9, 14, 20, 33, 50] * 2)
    d_f, k_f = 2.1, 1.7
    rg = (sizes / k_f) ** (1 / d_f)
    table = pd.DataFrame({"time_yr": [1.0] * 9 + [2.0] * 9, "size": sizes,
                          "gyration_radius": rg, "filling_factor": 0.5,
                          "coordination_number": 2.0, "binding_energy": sizes * 0.3})  # fmt: skip
    fits = fractal_fits(table, m_min=4)
    assert fits["time_yr"].tolist() == [1.0, 2.0] and fits["n"].tolist() == [7, 7]
    assert np.allclose(fits["d_f"], d_f, rtol=1e-12) and np.allclose(fits["k_f"], k_f)
    assert np.all(fits["d_f_err"] < 1e-10)
    assert np.allclose(fits["binding_energy_per_particle_mean"], 0.3)
    # a time with a single radius gives NaN, not an error
    one = fractal_fits(table.assign(gyration_radius=1.0), m_min=4)
    assert one["d_f"].isna().all()
    with pytest.raises(ValueError, match="m_min"):
        fractal_fits(table, m_min=1)
    with pytest.raises(ValueError, match="lacks the columns"):
        fractal_fits(table.drop(columns="filling_factor"))


def test_structure_figure_is_written(tmp_path):
    from PIL import Image

    from pyhybrid import plots
    from pyhybrid.analysis.structure import fractal_fits, population_structure

    table = population_structure([_population(tmp_path).path])
    out = tmp_path / "structure.png"
    plots.structure_figure({"1.0": table}, {"1.0": fractal_fits(table, m_min=3)}, [out], dpi=50)
    assert Image.open(out).format == "PNG" and out.stat().st_size > 5000
    with pytest.raises(ValueError, match="no structure tables"):
        plots.structure_figure({}, {}, [out])


def test_binding_energy_is_minus_the_cores_coulomb_energy():
    """The analysis value and the DEM core's Coulomb energy (physics.md section 4, the exact
    pairwise sum of hyb_energies) are the same quantity computed twice: they must agree."""
    from pyhybrid import core
    from pyhybrid.aggregation import ballistic_agglomerate

    agg = ballistic_agglomerate(30, 1.1, np.random.default_rng(2))
    z = np.zeros_like(agg.positions)
    e = core.energies(ph.ContactParams(), core.State.make(agg.positions, z, z, agg.charges))
    assert st.coulomb_binding_energy(agg.positions, agg.charges) == pytest.approx(
        -e["coulomb"], rel=1e-12)
