"""Per-decision statistics under the +-5 % speed noise (physics.md section 5.4) and the
heading demo (section 5.5), through the ``minibots simulate`` driver."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from minibots.config import Config
from minibots.physics.simulate import build_spec, simulate

pytestmark = pytest.mark.kernel


def config(**control) -> Config:
    cfg = Config()
    return replace(cfg, robot=replace(cfg.robot, control=replace(cfg.robot.control, **control)))


def decisions(cfg: Config, robots: int, seed: int = 0) -> dict:
    """One 2-s decision from rest of fwd and cw, ``robots`` noisy copies each."""
    spec = build_spec(cfg.robot, ["fwd", "cw"], None, None, 2.0, robots, seed, 10.0)
    fwd, cw = simulate(cfg, spec).cases
    return {"fwd": fwd, "cw": cw}


# Section 5.4 (mean, std over n = 16 decisions of the reference integration).
SPEC_N = 16
TABLE = {
    ("locked", "control"): {("fwd", "dx_um"): (2936, 10), ("fwd", "dpsi_deg"): (0.00, 0.03),
                            ("cw", "dpsi_deg"): (-10.94, 0.04), ("cw", "dx_um"): (1, 9)},
    ("locked", "decision"): {("fwd", "dx_um"): (3006, 384), ("fwd", "dy_um"): (-2, 12),
                             ("fwd", "dpsi_deg"): (-0.05, 1.12),
                             ("cw", "dpsi_deg"): (-11.14, 1.54), ("cw", "dx_um"): (16, 358),
                             ("cw", "dy_um"): (6, 47)},
    ("free", "control"): {("fwd", "dx_um"): (3018, 55), ("fwd", "dy_um"): (-63, 396),
                          ("fwd", "dpsi_deg"): (-0.61, 4.71), ("cw", "dpsi_deg"): (-9.04, 0.68),
                          ("cw", "dx_um"): (155, 549), ("cw", "dy_um"): (781, 241)},
    ("free", "decision"): {("fwd", "dx_um"): (3112, 437), ("fwd", "dy_um"): (4, 102),
                           ("fwd", "dpsi_deg"): (-0.06, 1.01), ("cw", "dpsi_deg"): (-8.86, 1.32),
                           ("cw", "dx_um"): (159, 365), ("cw", "dy_um"): (905, 90)},
}


def check_against_table(got: dict, table: dict, n: int, sigmas: float = 2.0,
                        factor: float = 2.0) -> None:
    """Means agree within ``sigmas`` standard errors of the difference of two sample means
    (the spec's +-2 sigma / sqrt(n), applied to both samples); stds within ``factor``."""
    for (pattern, key), (mean, std) in table.items():
        row = got[pattern]
        tol = sigmas * std * math.sqrt(1 / SPEC_N + 1 / n)
        assert abs(row[f"{key}_mean"] - mean) <= tol, (pattern, key, row[f"{key}_mean"], mean)
        if std >= 1 or key == "dpsi_deg":
            assert std / factor <= row[f"{key}_std"] <= factor * std + 0.02, (
                pattern, key, row[f"{key}_std"], std)


@pytest.mark.parametrize("hold", ["control", "decision"])
def test_noise_statistics_phase_locked(hold):
    got = decisions(config(noise_hold=hold), robots=SPEC_N)
    check_against_table(got, TABLE[("locked", hold)], SPEC_N)
    # unequal eccentric amplitudes (held noise) unload a leg only on rare steps
    assert got["fwd"]["unloaded_share"] < 0.01 and got["cw"]["unloaded_share"] < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("hold", ["control", "decision"])
def test_noise_statistics_free_phase(hold):
    """Free phase: the spec calls its confidence low (the phase random-walks and a leg
    unloads often), so the check is looser: 3 standard errors, stds within 3x."""
    got = decisions(config(noise_hold=hold, phase_lock=False), robots=32, seed=1)
    check_against_table(got, TABLE[("free", hold)], 32, sigmas=3.0, factor=3.0)
    # rotation drifts sideways towards +y (section 5.4) and unloads a leg (section 5.2)
    assert got["cw"]["dy_um_mean"] > 300
    assert got["fwd"]["unloaded_share"] > 0.05


@pytest.mark.fast
@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_heading_demo_turns_then_translates(noise):
    """chi = 45 deg from psi = 0, six decisions, phase-locked (section 5.5)."""
    cfg = config(noise=noise)
    spec = build_spec(cfg.robot, None, None, ["45"], 12.0, 1, 0, 10.0)
    (case,) = simulate(cfg, spec).cases
    ends = case["decision_ends"]
    assert [round(e["psi_deg"], 1) for e in ends[:3]] == pytest.approx([10.9, 21.9, 32.9],
                                                                      abs=0.11)
    assert 43.0 < ends[3]["psi_deg"] < 45.0          # the turn ends in decision 4
    for e, (x, y) in zip(ends[4:], ((2094, 2032), (4233, 4045))):
        assert abs(e["X_um"] / x - 1) < 0.02 and abs(e["Y_um"] / y - 1) < 0.02, e
        assert abs(e["psi_deg"] - ends[3]["psi_deg"]) < 0.2   # translating, not turning
