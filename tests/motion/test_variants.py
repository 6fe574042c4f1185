"""Controller variants as data (krlopt/motion/variants.py, [[motion.variant]] of the description)."""

import dataclasses

import numpy as np
import pytest

from krlopt.motion.base import Approximation, PtpSegment
from krlopt.motion.controller import (
    ControllerMotion,
    MotionDataError,
    motion_parameters,
    power_timed_duration,
)
from krlopt.motion.energy import dc_bus
from krlopt.motion.models import has_motion_data
from krlopt.motion.variants import motion_variants, stored_variants
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from krlopt.robot.friction import load_friction
from tests.thesis import ADJUSTED, START
from tests.thesis import END as HOME


def _with_motion(desc, **changes):
    return dataclasses.replace(desc, raw={**desc.raw, "motion": {**desc.raw["motion"], **changes}})


def _with_variants(desc, *entries):
    return _with_motion(desc, variant=list(entries))


def test_default_first_and_the_description_itself():
    desc = load_robot()
    variants = motion_variants(desc)
    assert variants[0].name == "default" and variants[0].desc is desc
    names = [v.name for v in variants]
    assert len(set(names)) == len(names)
    assert {"torque_directional", "wrist_capped"} <= set(names)
    assert motion_variants(desc) == variants  # the same objects: build_dynamics' cache hits
    assert all(a.desc is b.desc for a, b in zip(motion_variants(desc), variants, strict=True))


def test_a_description_without_variants_gives_default_only():
    desc = load_robot()
    plain = _with_motion(desc)
    plain.raw["motion"] = {k: v for k, v in desc.raw["motion"].items() if k != "variant"}
    (only,) = motion_variants(plain)
    assert only.name == "default" and only.desc is plain


def test_names_pick_a_subset_default_first_and_unknown_names_are_listed():
    desc = load_robot()
    picked = motion_variants(desc, ["wrist_capped"])
    assert [v.name for v in picked] == ["default", "wrist_capped"]
    text = motion_variants(desc, "replan, wrist_capped")  # as --variants a,b gives it
    assert [v.name for v in text] == ["default", "wrist_capped", "replan"]  # the description's order
    with pytest.raises(ValueError, match=r"'nonesuch'.*known: default, .*wrist_capped"):
        motion_variants(desc, ["nonesuch"])


def test_a_variant_runs_unchanged_through_build_dynamics_and_the_controller():
    desc = load_robot()
    capped = next(v for v in motion_variants(desc) if v.name == "wrist_capped")
    par = motion_parameters(capped.desc)
    assert np.array_equal(par.acceleration_cap_deg_s2[3:], [260.0, 260.0, 400.0])
    assert par.acc_torque_share == capped.desc.raw["motion"]["acc_torque_share"]
    assert "variant" not in capped.desc.raw["motion"]
    dyn, nominal = build_dynamics(capped.desc, friction=False), build_dynamics(desc, friction=False)
    assert dyn.desc is capped.desc and nominal.desc is desc  # the cache is per description object
    start = np.zeros(6) + [0, -90, 90, 0, 0, 0]
    end = start + [0, 0, 0, 90, 0, 0]  # a wrist-led move: the cap bites
    t_cap = ControllerMotion().run(dyn, start, [PtpSegment(end)]).duration_s
    t_nom = ControllerMotion().run(nominal, start, [PtpSegment(end)]).duration_s
    assert t_cap > t_nom + 0.1


def test_friction_scale_scales_every_friction_term():
    desc = load_robot()
    v = motion_variants(_with_variants(desc, {"name": "wet", "source": "test", "friction_scale": 1.25}))[1]
    base, wet = load_friction(desc), load_friction(v.desc)
    assert np.allclose(wet.coulomb_nm, 1.25 * base.coulomb_nm)
    assert np.allclose(wet.viscous_nms, 1.25 * base.viscous_nms)
    assert np.array_equal(wet.stribeck_rad_s, base.stribeck_rad_s)
    assert "variant wet" in wet.source


@pytest.mark.parametrize(("entry", "says"), [
    ({"name": "bad", "source": "s", "acc_torque_share": 1.5}, r"'bad'.*acc_torque_share"),
    ({"name": "bad", "source": "s", "blend": "morph"}, r"'bad'.*blend"),
    ({"name": "bad", "source": "s", "acceleration_cap": [1] * 6}, r"'bad'.*unknown key.*acceleration_cap"),
    ({"name": "bad"}, r"'bad'.*source"),
    ({"source": "s"}, r"number 1.*name"),
    ({"name": "bad", "source": "s", "friction_scale": -1}, r"'bad'.*friction_scale"),
    ({"name": "default", "source": "s", "blend": "replan"}, r"'default'.*only a source"),
])
def test_a_bad_variant_is_an_error_naming_the_file_and_the_variant(entry, says):
    desc = _with_variants(load_robot(), entry)
    with pytest.raises(MotionDataError, match=says) as err:
        motion_variants(desc)
    assert str(desc.path) in str(err.value)


def test_two_variants_with_one_name_are_an_error():
    entry = {"name": "twice", "source": "s"}
    with pytest.raises(MotionDataError, match="'twice'.*twice"):
        motion_variants(_with_variants(load_robot(), entry, entry))


# #24 defect 4b: an invalid [motion] table fell back to the polynomial as "has no [motion] data"
def test_an_invalid_motion_table_is_an_error_not_a_fallback():
    desc = load_robot()
    bad = _with_motion(desc, acc_torque_share=1.5)
    with pytest.raises(MotionDataError, match=r"kr210-r2700-2.toml: \[motion\] acc_torque_share"):
        has_motion_data(bad)
    with pytest.raises(MotionDataError, match=r"\[motion\] unknown key.*acc_torque_shar\b"):
        has_motion_data(_with_motion(desc, acc_torque_shar=0.4))
    with pytest.raises(MotionDataError, match=r"\[motion\] acc_torque_share must be a number"):
        has_motion_data(_with_motion(desc, acc_torque_share="0.4"))
    assert has_motion_data(desc)
    none = dataclasses.replace(desc, raw={k: v for k, v in desc.raw.items() if k != "motion"})
    assert has_motion_data(none) is False  # only a description without [motion] falls back


# ------------------------------------------------ each shipped variant's calibration and membership

MEASURED_J = np.array([2553.0, 2254.0])  # thesis table 7.2, gear-side with friction
VIA_PROGRAM = [PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)), PtpSegment(HOME)]
REQUIRED = {"default", "torque_directional", "wrist_capped", "planning_accelerations", "replan",
            "first_order", "friction_plus_25", "friction_minus_25"}  # issue 25 item 1


def _figures(variant):
    """Original's power-timed duration (fine grid), the via program's extra time and both
    gear-side energies with the variant's friction, computed here from the library alone."""
    rigid, wet = build_dynamics(variant.desc, friction=False), build_dynamics(variant.desc)
    share = variant.desc.raw["motion"].get("thesis_timing_power_share", 0.06)
    model = ControllerMotion()
    fine = model.run(rigid, START, [PtpSegment(HOME)], step=0.001)
    runs = [model.run(rigid, START, [PtpSegment(HOME)]),
            model.run(rigid, START, VIA_PROGRAM)]
    energy = np.array([dc_bus(wet.torques(np.radians(r.q), np.radians(r.qd), np.radians(r.qdd))
                              * np.radians(r.qd), r.energy_dt_s) for r in runs])
    dt = power_timed_duration(rigid, runs[1], share) - power_timed_duration(rigid, runs[0], share)
    return power_timed_duration(rigid, fine, share), dt, energy


def test_the_set_covers_what_the_public_facts_leave_open():
    assert REQUIRED <= {v.name for v in stored_variants(load_robot())}


def test_a_variant_outside_the_rule_is_stored_but_comes_only_by_name():
    """constant planning accelerations contradict domain.md section 10 rule 5 (recorded plans depend
    on pose and load): stored for studies, never in the set a via point must hold on."""
    desc = load_robot()
    members = [v.name for v in motion_variants(desc)]
    assert "planning_accelerations" not in members and len(members) == 8
    picked = motion_variants(desc, "planning_accelerations")
    assert [v.name for v in picked] == ["default", "planning_accelerations"]
    assert not picked[1].member and picked[1].desc.raw["motion"]["acceleration"] == "planning"


@pytest.fixture(scope="module")
def figures():
    return {v.name: _figures(v) for v in motion_variants(load_robot())}


@pytest.mark.parametrize("name", [v.name for v in motion_variants(load_robot())])
def test_each_variant_is_calibrated_on_the_measured_original_and_is_a_member(figures, name):
    t0, dt, energy = figures[name]
    assert t0 == pytest.approx(1.20, abs=0.005)  # its own k: calibrated (membership: +-0.03 s)
    assert np.all(np.abs(energy / MEASURED_J - 1) <= 0.06)  # each energy within +-6 %
    assert 0.0 < dt <= 0.31 + 1e-9  # the via program longer, not beyond the measurement's bound


def test_the_sets_via_time_contains_the_measured_0_2_s(figures):
    dts = [dt for _, dt, _ in figures.values()]
    assert min(dts) < 0.2 <= max(dts) + 0.004  # within one 4 ms sample of the power timing
    assert figures["wrist_capped"][1] == pytest.approx(0.20, abs=0.01)  # the study's +0.200 s


def test_a_variants_k_is_the_root_of_its_calibration():
    """k re-derived here (brentq on the original's power-timed 1.20 s) for one variant of each
    second constant: the stored constants are the calibration's, not hand-set."""
    from scipy.optimize import brentq

    for v in motion_variants(load_robot(), ["wrist_capped", "friction_plus_25"])[1:]:
        rigid = build_dynamics(v.desc, friction=False)
        par = motion_parameters(v.desc)
        share = v.desc.raw["motion"].get("thesis_timing_power_share", 0.06)

        def excess(k, par=par, rigid=rigid, share=share):
            m = ControllerMotion(dataclasses.replace(par, acc_torque_share=k))
            run = m.run(rigid, START, [PtpSegment(HOME)], step=0.001)
            return power_timed_duration(rigid, run, share) - 1.2

        assert brentq(excess, 0.2, 1.0, xtol=1e-5) == pytest.approx(par.acc_torque_share, abs=0.002)


def test_optimize_with_an_invalid_motion_table_fails_the_move_naming_the_key(tmp_path):
    """#24 4b through the command: the move fails with the file and key, it is not quietly
    optimised on the polynomial."""
    import json
    from pathlib import Path

    from click.testing import CliRunner

    from krlopt.cli import cli

    root = Path(__file__).resolve().parents[2]
    text = (root / "robots" / "kr210-r2700-2.toml").read_text(encoding="utf-8")
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("\nacc_torque_share = 0.4246\nthesis", "\nacc_torque_share = 1.5\nthesis", 1),
                   encoding="utf-8")
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["optimize", str(root / "samples" / "kleben_seitenwand"), "-o", str(out),
                                   "--robot", str(bad), "--format", "json"])
    assert res.exception is None or isinstance(res.exception, SystemExit), res.output
    moves = json.loads(res.output)["moves"]
    assert [m["status"] for m in moves] == ["failed"]
    assert "bad.toml: [motion] acc_torque_share must be in (0, 1]" in json.dumps(moves)
    assert "polynomial" not in json.dumps(moves)


def test_the_variants_share_the_arms_models_and_keep_their_own_description():
    desc = load_robot()
    dyns = [build_dynamics(v.desc) for v in motion_variants(desc)]
    assert len({id(d.model) for d in dyns}) == 1  # one Pinocchio build for the whole set
    assert all(d.desc is v.desc for d, v in zip(dyns, motion_variants(desc), strict=True))
    wet = {v.name: d.friction for v, d in zip(motion_variants(desc), dyns, strict=True)}
    assert np.allclose(wet["friction_plus_25"].coulomb_nm, 1.25 * wet["default"].coulomb_nm)
    # another arm (a field other than raw changed) is built on its own
    other = dataclasses.replace(desc, rated_payload_kg=100.0)
    assert build_dynamics(other).model is not dyns[0].model


def test_the_study_tool_regenerates_the_stored_constants():
    """tools/study_controller_model.py --variants re-runs both fits (k, and the friction scale or
    the timing threshold) and prints the toml lines: they are the stored ones."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    names = ["wrist_capped", "friction_plus_25"]
    out = subprocess.run([sys.executable, str(root / "tools" / "study_controller_model.py"), "--variants",
                          *names], capture_output=True, text=True, check=True, cwd=root).stdout
    lines = out[out.index("toml lines"):].splitlines()
    for v in motion_variants(load_robot(), names)[1:]:
        block = lines[lines.index(f"# {v.name}") + 1:]
        block = block[:next((i for i, x in enumerate(block) if x.startswith("#")), len(block))]
        printed = dict(x.split(" = ") for x in block)
        motion = v.desc.raw["motion"]
        assert float(printed["acc_torque_share"]) == motion["acc_torque_share"]
        share = float(printed.get("thesis_timing_power_share", 0.06))
        assert share == motion.get("thesis_timing_power_share", 0.06)
        stored = [e for e in load_robot().raw["motion"]["variant"] if e["name"] == v.name][0]
        assert float(printed.get("friction_scale", 1.0)) == stored.get("friction_scale", 1.0)
    assert out.count(" yes\n") == 3  # default and both: members
