"""The helper process that compiles the stepper while the first prediction compiles the kernel."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from pantomime import InstructionSet, simulate
from pantomime.numerics import compile_helper, dopri5
from pantomime.sets import set_path


def test_the_helper_compiles_the_state_type_a_prediction_uses(arm):
    # if the types drifted apart, the helper would fill the cache with code nobody loads
    simulate(arm, InstructionSet.from_csv(set_path("reach")), 9.81, duration=0.05, check_start=False)
    used = {signature[0] for signature in dopri5.step_arm.signatures}
    assert used == {compile_helper.stepper_state_type()}


def test_switched_off_it_starts_nothing(monkeypatch):
    monkeypatch.setenv(compile_helper.SWITCH, "0")
    monkeypatch.setattr(compile_helper, "_helper", None)
    assert not compile_helper.start()
    assert compile_helper._helper is None
    compile_helper.wait()  # nothing to wait for: returns at once


@pytest.mark.slow
def test_the_helper_fills_an_empty_cache_and_exits(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), compile_helper.SWITCH: "0"}
    done = subprocess.run([sys.executable, "-m", compile_helper.__name__], env=env, timeout=300, capture_output=True)
    assert done.returncode == 0, done.stderr.decode()
    indexed = {p.name.split("-")[0] for p in tmp_path.rglob("*.nbi")}
    assert {"dopri5.advance", "dopri5.resume", "dopri5.start", "dopri5.new_state"} <= indexed, indexed
