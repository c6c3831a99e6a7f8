"""Writing a plan: an existing plan is refused, and --overwrite leaves only the new plan's sets (never a user's)."""

from __future__ import annotations

import pytest

from pantomime import InstructionSet
from pantomime.identify.errors import IdentifyError
from pantomime.identify.plan import Plan
from pantomime.identify.plan_files import PLAN_MARK, write_plan
from pantomime.sets import set_path


def _plan() -> Plan:
    """A plan of the validation run alone: what write_plan does with sets, without the planner's minute."""
    reach = InstructionSet.from_csv(set_path("reach"))
    return Plan((), ("reach", reach), 0.1, 0.05, (0.05,), 6.0)


def test_overwrite_removes_an_earlier_plans_sets_and_keeps_the_users(arm, tmp_path):
    out = tmp_path / "plan"
    write_plan(out, arm, _plan(), "reach, 0 m/s^2")
    assert (out / "sets" / "reach_validate.csv").exists() and (out / "runs.toml").exists()
    stale = out / "sets" / "holds9.csv"  # a set of an earlier, larger plan
    stale.write_text((out / "sets" / "reach_validate.csv").read_text())
    mine = out / "sets" / "mine.csv"  # a set the user put there: not the plan's to remove
    mine.write_text("# my own set\nt [s],DELT1 [rad]\n0,0\n")
    with pytest.raises(IdentifyError, match=r"runs\.toml exists; choose another --out, or add --overwrite"):
        write_plan(out, arm, _plan(), "reach, 0 m/s^2")
    assert stale.exists()  # refused before anything was touched
    write_plan(out, arm, _plan(), "reach, 0 m/s^2", overwrite=True)
    assert not stale.exists() and mine.exists() and PLAN_MARK not in mine.read_text()
    assert sorted(p.name for p in (out / "sets").iterdir()) == ["mine.csv", "reach_validate.csv"]
