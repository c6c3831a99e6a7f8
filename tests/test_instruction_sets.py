"""Instruction-set files: validation, interpolation and error messages."""

import numpy as np
import pytest

from pantomime import InstructionSet, InstructionSetError
from pantomime.sets import SET_NAMES, set_path
from pantomime.simulation import simulate


def write(tmp_path, text, name="set.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def header(names):
    return "t [s]," + ",".join(f"{n} [rad]" for n in names)


def test_bundled_sets_load_and_fit_the_servo_ranges(arm):
    for name in SET_NAMES:
        ins = InstructionSet.from_csv(set_path(name)).reorder(arm.muscle_names)
        ins.check_range(arm.muscles.servo_range)
        assert ins.duration >= 5.0


def test_linear_interpolation_and_rates():
    ins = InstructionSet(np.array([0.0, 1.0, 3.0]), ("A", "B"), np.array([[0.0, 1.0], [1.0, 1.0], [0.0, 3.0]]))
    value, rate = ins.value_and_rate(2.0)
    np.testing.assert_allclose(value, [0.5, 2.0])
    np.testing.assert_allclose(rate, [-0.5, 1.0])
    # at a sample time the coming interval's slope; with a segment hint, that segment's formula
    np.testing.assert_allclose(ins.value_and_rate(1.0)[1], [-0.5, 1.0])
    np.testing.assert_allclose(ins.value_and_rate(1.0, segment_time=0.5)[1], [1.0, 0.0])
    np.testing.assert_allclose(ins(10.0), [0.0, 3.0])  # held after the end


def test_csv_round_trip(tmp_path):
    ins = InstructionSet(np.array([0.0, 0.5]), ("A", "B"), np.array([[0.1, 0.2], [0.3, 0.4]]))
    back = InstructionSet.from_csv(ins.to_csv(tmp_path / "x.csv", comment="made by a test"))
    np.testing.assert_array_equal(back.t, ins.t)
    np.testing.assert_array_equal(back.values, ins.values)


def test_cubic_interpolation_is_the_c2_spline_and_its_file_says_so(tmp_path):
    t = np.linspace(0.0, 2.0, 9)
    values = np.column_stack([np.sin(t), np.cos(2 * t)])
    ins = InstructionSet(t, ("A", "B"), values, "cubic")
    assert list(ins.breakpoints) == [0.0, 2.0]  # smooth: no restart at the samples
    # a cubic spline reproduces a cubic polynomial exactly (not-a-knot ends)
    cubic = InstructionSet(t, ("A",), (t**3 - t)[:, None], "cubic")
    value, rate = cubic.value_and_rate(1.3)
    np.testing.assert_allclose([value[0], rate[0]], [1.3**3 - 1.3, 3 * 1.3**2 - 1], rtol=1e-12)
    np.testing.assert_allclose(cubic.slopes[:, 0], 3 * t**2 - 1, rtol=1e-12, atol=1e-12)
    # the file declares it; reading it back gives the same set, and an override wins
    path = ins.to_csv(tmp_path / "smooth.csv")
    assert "# interpolation: cubic" in path.read_text()
    back = InstructionSet.from_csv(path)
    assert back.interpolation == "cubic"
    np.testing.assert_allclose(back.value_and_rate(0.7)[1], ins.value_and_rate(0.7)[1], rtol=1e-9)
    assert InstructionSet.from_csv(path, "linear").interpolation == "linear"
    # a linear set's file stays as before (no interpolation line)
    assert "interpolation" not in InstructionSet(t, ("A", "B"), values).to_csv(tmp_path / "lin.csv").read_text()


def test_unknown_interpolation_line_names_file_and_line(tmp_path):
    path = write(tmp_path, "# interpolation: spline\n" + header(["A", "B"]) + "\n0,1,1\n1,1,1\n")
    with pytest.raises(InstructionSetError, match=r"line 1.*interpolation 'spline' unknown") as info:
        InstructionSet.from_csv(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    "body, message",
    [
        ("0,1,1\n0,1,1\n", r"line 3, column 't \[s\]': time 0 does not increase"),
        ("0,1,1\n1,nan,1\n", "line 3, column 'A \\[rad\\]': nan is not finite"),
        ("0,1,1\n1,x,1\n", "'x' is not a number"),
        ("0,1\n", "line 2: 2 values for 3 header columns"),
    ],
)
def test_bad_rows_name_file_line_and_column(tmp_path, body, message):
    path = write(tmp_path, header(["A", "B"]) + "\n" + body)
    with pytest.raises(InstructionSetError, match=message) as info:
        InstructionSet.from_csv(path)
    assert str(path) in str(info.value)


def test_bad_header_units(tmp_path):
    with pytest.raises(
        InstructionSetError, match=r"column 'A \[deg\]': unit \[deg\] where \[rad\] is expected.*1 deg = "
    ):
        InstructionSet.from_csv(write(tmp_path, "t [s],A [deg]\n0,1\n"))
    with pytest.raises(InstructionSetError, match="must be 't \\[s\\]'"):
        InstructionSet.from_csv(write(tmp_path, "time [s],A [rad]\n0,1\n"))


def test_unknown_and_missing_muscles_are_named(arm, tmp_path):
    names = list(arm.muscle_names)
    wrong = ["BICshort" if n == "BRA" else n for n in names]
    path = write(tmp_path, header(wrong) + "\n0," + ",".join(["3.1"] * 12) + "\n1," + ",".join(["3.1"] * 12) + "\n")
    with pytest.raises(InstructionSetError, match="unknown muscle column.*BICshort"):
        simulate(arm, InstructionSet.from_csv(path), 9.81)
    partial = InstructionSet(np.array([0.0, 1.0]), tuple(names[:-1]), np.full((2, 11), 3.1))
    with pytest.raises(InstructionSetError, match=f"no column for muscle.*{names[-1]}"):
        partial.reorder(names)


def test_out_of_range_command_is_refused_before_integrating(arm, tmp_path):
    path = write(
        tmp_path,
        header(arm.muscle_names) + "\n0," + ",".join(["3.1"] * 12) + "\n1," + ",".join(["7.0"] + ["3.1"] * 11) + "\n",
    )
    with pytest.raises(InstructionSetError, match="sample 2 .*DELT1.*outside the servo range"):
        simulate(arm, InstructionSet.from_csv(path), 9.81)


def test_from_function():
    ins = InstructionSet.from_function(("A",), lambda t: [np.sin(t)], np.linspace(0, 1, 11))
    np.testing.assert_allclose(ins.values[:, 0], np.sin(np.linspace(0, 1, 11)))


@pytest.mark.parametrize("interpolation", ["linear", "previous", "pchip", "cubic"])
def test_sample_is_value_and_rate_at_many_times(interpolation):
    t = np.array([0.0, 0.4, 1.0, 1.5, 2.5])
    values = np.column_stack([np.sin(3 * t), t**2])
    ins = InstructionSet(t, ("A", "B"), values, interpolation)
    times = np.array([-1.0, 0.0, 0.1, 0.4, 0.77, 1.5, 2.2, 2.5, 3.0])
    value, rate = ins.sample(times)
    for k, time in enumerate(times):
        expected = ins.value_and_rate(float(time))
        np.testing.assert_allclose(value[k], expected[0], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(rate[k], expected[1], rtol=1e-13, atol=1e-15)
