"""The tabular MDPs against the reference values of tabular.md section 2.7 (computed there
by an independent re-implementation) and the layout facts of sections 2-3."""
import numpy as np
import pytest

from discor_platform.tabular import GRID_NAMES, build_mdp
from discor_platform.tabular.grids import layout, state_of
from discor_platform.tabular.mdp import boltzmann, expected_return, reachable, soft_value

GAMMA = 0.95


def _steps_to(mdp, target: int) -> int:
    """Breadth-first search over the support of P: the fewest actions from rho0 to target."""
    seen = mdp.rho0 > 0
    A = mdp.n_actions
    for k in range(1, 10 * mdp.n_states):
        rows = np.flatnonzero(np.repeat(seen, A))
        seen = seen.copy()
        seen[mdp.P[rows].indices] = True
        if seen[target]:
            return k
    raise AssertionError("unreachable")

# env, alpha, S, A, s0, V*(s0), R_exp legacy, R_exp noisy, R_rand  (tabular.md 2.7)
REFERENCE = [
    ("grid16randomobs", 0.01, 256, 5, 136, 13.1562, 41.499, 40.991, 4.2458),
    ("grid16randomobs", 0.1, 256, 5, 136, 14.5459, 40.848, 40.323, 4.2458),
    ("grid16randomsparse", 0.01, 256, 5, 136, 8.4068, 34.000, 32.483, 0.0027),
    ("grid16randomsparse", 0.1, 256, 5, 136, 9.6017, 33.935, 32.403, 0.0027),
    ("cliffwalk", 0.01, 26, 2, 0, 2.9583, 10.000, 10.000, 0.0000),
    ("cliffwalk", 0.1, 26, 2, 0, 3.3301, 10.000, 10.000, 0.0000),
    ("sparsegraph", 0.01, 501, 3, 0, 6.4410, 10.000, 10.000, 0.0005),
    ("sparsegraph", 0.1, 501, 3, 0, 7.6977, 8.913, 8.913, 0.0005),
    ("mountaincar", 0.01, 1793, 3, 918, 1.1705, 10.000, 10.000, 0.0000),
    ("mountaincar", 0.1, 1793, 3, 918, 2.4339, 9.999, 9.999, 0.0000),
]


@pytest.mark.parametrize("name,alpha,S,A,s0,v0,r_exp,r_exp_noisy,r_rand", REFERENCE)
def test_reference_values(name, alpha, S, A, s0, v0, r_exp, r_exp_noisy, r_rand):
    mdp = build_mdp(name)
    assert (mdp.n_states, mdp.n_actions) == (S, A)
    assert mdp.rho0[s0] == 1.0
    q_star = mdp.q_star(GAMMA, alpha)
    assert soft_value(q_star, alpha)[s0] == pytest.approx(v0, abs=5e-5)
    pi = boltzmann(q_star, alpha)
    assert expected_return(mdp, pi, legacy_rollouts=True) == pytest.approx(r_exp, abs=5e-4)
    assert expected_return(mdp, pi, legacy_rollouts=False) == pytest.approx(r_exp_noisy, abs=5e-4)
    uniform = np.full((S, A), 1.0 / A)
    assert expected_return(mdp, uniform) == pytest.approx(r_rand, abs=5e-5)


def test_the_five_grids_share_one_layout_and_dynamics():
    walls, goal = layout()
    assert goal == (0, 0) and len(walls) == 51
    assert sorted(walls)[:6] == [(0, 10), (1, 2), (1, 8), (1, 9), (2, 3), (2, 5)]
    assert sorted(walls)[-3:] == [(14, 12), (15, 4), (15, 8)]
    first = build_mdp(GRID_NAMES[0])
    for name in GRID_NAMES[1:]:
        assert (build_mdp(name).P != first.P).nnz == 0
    assert reachable(first).sum() == 205  # every non-wall cell
    # 5% action noise. From the start (walls to the left and below), NOOP stays with
    # 0.95 + 0.01 (noop) + 0.01 (left, blocked) + 0.01 (down, blocked); up and right get 0.01.
    row = first.P[state_of(8, 8) * 5].toarray().ravel()
    assert row[state_of(8, 8)] == pytest.approx(0.98)
    assert row[state_of(8, 7)] == pytest.approx(0.01) and row[state_of(9, 8)] == pytest.approx(0.01)


def test_grid_shortest_path_is_16_moves():
    assert _steps_to(build_mdp("grid16randomobs"), state_of(0, 0)) == 16


@pytest.mark.parametrize("name,first4,total", [
    ("grid16randomobs", [0.09763, 0.43038, 0.20553, 0.08977], -11.207182),
    ("grid16smoothobs", [0.42659, -0.39337, -0.31324, -0.03371], -105.117949),
    ("cliffwalk", [0.09763, 0.43038, 0.20553, 0.08977], -7.057251),
    ("sparsegraph", [0.09763, 0.43038, 0.20553, 0.08977], 14.665598),
])
def test_observation_checksums(name, first4, total):
    features = build_mdp(name).features
    np.testing.assert_allclose(features[0, :4], first4, atol=5e-6)
    assert float(features.astype(np.float64).sum()) == pytest.approx(total, abs=1e-4)


def test_smooth_and_onehot_observations():
    smooth = build_mdp("grid16smoothsparse").features
    np.testing.assert_allclose(smooth[136, :4], [0.12649, -0.19920, 0.08303, 0.16516], atol=5e-6)
    onehot = build_mdp("grid16onehot").features
    assert onehot.shape == (256, 32)  # one-hot x || one-hot y, not 256-dim
    s = state_of(3, 11)
    assert onehot[s].nonzero()[0].tolist() == [3, 16 + 11]


def test_sparse_reward_is_one_per_step_at_the_goal():
    dense, sparse = build_mdp("grid16randomobs"), build_mdp("grid16randomsparse")
    assert sparse.R.sum() == 5 and (sparse.R[0] == 1).all()
    assert dense.R[state_of(1, 0), 0] == pytest.approx(1 - 1 / 16) and dense.R[state_of(8, 8), 0] == 0


def test_sparsegraph_needle_path():
    mdp = build_mdp("sparsegraph")
    assert reachable(mdp).sum() == 400
    assert (mdp.R[173] == 10).all() and mdp.R.sum() == 30  # state 173 pays 10 on moving to absorb
    path, s = [(0, 2), (416, 1), (421, 2), (270, 2), (253, 2), (496, 2), (279, 2), (370, 1), (122, 2)], 0
    for state, action in path:
        assert s == state
        s = int(mdp.P[s * 3 + action].indices[0])
    assert s == 173
    assert mdp.P[0].indices[0] == 0  # action 0 is a self-loop


def test_cliffwalk_and_mountaincar_structure():
    cw = build_mdp("cliffwalk")
    assert cw.P[24 * 2 + 1].indices[0] == 25 and cw.R[24, 1] == 10  # into absorb, paying 10
    assert cw.P[5 * 2 + 0].indices[0] == 0                           # a wrong step falls back
    mc = build_mdp("mountaincar")
    np.testing.assert_allclose(mc.features[918], [-0.5125, 0.0], atol=1e-6)
    np.testing.assert_allclose(mc.features[-1], [-1.2, 0.06], atol=1e-6)
    assert reachable(mc).sum() == 1376
    # The fastest route to the absorbing state takes 44 steps.
    assert _steps_to(mc, mc.n_states - 1) == 44


def test_tree_mdp_structure():
    mdp = build_mdp("tree", 3)
    assert mdp.n_states == 2 ** 4 - 1 + 1 and mdp.horizon == 5
    assert expected_return(mdp, np.tile([0.0, 1.0], (mdp.n_states, 1))) == 1.0  # the all-right path
    assert expected_return(mdp, np.full((mdp.n_states, 2), 0.5)) == pytest.approx(2 ** -3)
    # Aliased: states of one depth share their one-hot part.
    assert (mdp.features[1, :5] == mdp.features[2, :5]).all()
