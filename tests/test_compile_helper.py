"""The helper process that compiles part of the hot path while the first prediction compiles the rest."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections import Counter

import numba
import pytest

from pantomime import InstructionSet, simulate
from pantomime.numerics import compile_helper, dopri5, kernels
from pantomime.sets import set_path


def test_the_helper_compiles_the_signatures_a_prediction_uses(arm):
    # if the types drifted apart, the helper would fill the cache with code nobody loads
    simulate(arm, InstructionSet.from_csv(set_path("reach")), 9.81, duration=0.05)
    assert {signature[0] for signature in dopri5.step_arm.signatures} == {compile_helper.stepper_state_type()}
    # arm_forces typed afresh (not loaded from the cache), so its pieces learn the signatures it calls them with
    numba.njit(error_model="numpy")(kernels.arm_forces.py_func).compile(kernels.arm_forces.signatures[0])
    for dispatcher, signature in compile_helper.kernel_pieces(compile_helper.bundled_dynamics()):
        assert tuple(signature) in dispatcher.signatures, (dispatcher.py_func.__name__, dispatcher.signatures)


def test_switched_off_it_starts_nothing(monkeypatch):
    monkeypatch.setenv(compile_helper.SWITCH, "0")
    monkeypatch.setattr(compile_helper, "_helper", None)
    assert not compile_helper.start()
    assert compile_helper._helper is None
    compile_helper.kernel_cached()  # nothing to tell, nothing to wait for: both return at once
    compile_helper.wait_for("stepper")


@pytest.mark.slow
def test_the_helper_fills_an_empty_cache_and_reports_each_stage(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), compile_helper.SWITCH: "0"}
    done = subprocess.run(
        [sys.executable, "-m", compile_helper.__name__], input=b"kernel\n", env=env, timeout=600, capture_output=True
    )
    assert done.returncode == 0, done.stderr.decode()
    assert done.stdout.split() == [b"stepper", b"observe"]
    indexed = {p.name.split("-")[0] for p in tmp_path.rglob("*.nbi")}
    wanted = {"dopri5.advance", "dopri5.resume", "dopri5.start", "dopri5.new_state", "arm_pass.observe_batch"}
    pieces = {"arm_pass.generalized_forces", "arm_pass.energy_rates", "arm_pass.upper_arm_torques"}
    assert wanted | pieces <= indexed, indexed
    # one signature each: a second is a second compile (a literal argument once made one)
    signatures = Counter(p.name.split("-")[0] for p in tmp_path.rglob("*.nbc"))
    assert {name for name, n in signatures.items() if n > 1} == set(), signatures


SWITCH_AT_NUMBA_IMPORT = """
import os, sys
class Watch:  # reports the switch when numba is first imported
    def find_spec(self, name, path=None, target=None):
        if name == "numba":
            print(os.environ.get("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING"))
            sys.meta_path.remove(self)
sys.meta_path.insert(0, Watch())
import pantomime.numerics.kernels
"""


def test_numba_error_colouring_is_off_before_numba_is_imported():
    # where colorama is installed, colouring the typing errors of failed overload templates
    # cost 3-4 % of a first run's compile; numba reads the switch at its first import
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING"}
    done = subprocess.run(
        [sys.executable, "-c", SWITCH_AT_NUMBA_IMPORT], env=env, timeout=120, capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == ["1"], done.stdout


def test_waiting_for_the_helper_to_end_is_compile_time_not_prediction_time(monkeypatch):
    # after its last report the helper ends; the wait for that is part of the first run's
    # compiling, so the prediction's wall_time_s leaves it out
    from pantomime.numerics import compiled_cache

    reporter = subprocess.Popen(
        [sys.executable, "-c", "print('stepper observe')"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0
    )
    reporter.wait()  # its reports wait in the pipe: wait_for finds them at once
    monkeypatch.setattr(compile_helper, "_helper", reporter)
    monkeypatch.setattr(compile_helper, "_owner", os.getpid())
    monkeypatch.setattr(compile_helper, "_told", True)
    monkeypatch.setattr(compile_helper, "_reported", set())
    ended = []

    def slow_stop():  # a helper that takes a while to end
        time.sleep(0.05)
        ended.append(True)

    monkeypatch.setattr(compile_helper, "stop", slow_stop)
    before = compiled_cache.compile_seconds()
    compile_helper.wait_for("observe")
    reporter.stdin.close()
    reporter.stdout.close()
    assert ended and compiled_cache.compile_seconds() - before >= 0.05
