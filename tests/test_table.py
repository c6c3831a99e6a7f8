"""The one CSV reader and writer (pantomime.table) and every format read through it."""

import codecs

import numpy as np
import pytest

from pantomime import GravityError, InstructionSet, InstructionSetError
from pantomime.calibrate.errors import CalibrationDataError
from pantomime.calibrate.table import read_table as read_calibration_table
from pantomime.errors import DataFileError
from pantomime.observe.errors import ObservationError
from pantomime.observe.table import read_table as read_observation_table
from pantomime.physics.gravity import from_csv as read_gravity
from pantomime.table import CsvTable, CsvWriter, write_csv

SET = "# a set\nt [s],A [rad],B [rad]\n0,0.5,1.25\n1.5,0.75,-2\n"


def write(tmp_path, text, name="x.csv", encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return path


def spreadsheet(text: str) -> str:
    """The same table as a European spreadsheet saves it: ';' between cells, decimal commas."""
    return "\n".join(
        line if line.startswith("#") else line.replace(",", ";").replace(".", ",") for line in text.split("\n")
    )


def test_header_units_comments_and_metadata(tmp_path):
    table = CsvTable.read(write(tmp_path, "# free text\n# frame: camera\n# note:  two words \n" + SET))
    assert [(c.name, c.unit) for c in table.columns] == [("t", "s"), ("A", "rad"), ("B", "rad")]
    assert table.header_line == 5 and list(table.lines) == [6, 7]
    assert table.meta == {"frame": ("camera", 2), "note": ("two words", 3)}
    np.testing.assert_array_equal(table.floats(table.column("B", "rad")), [1.25, -2.0])
    assert [c.text for c in table.comments][:2] == ["free text", "frame: camera"]


@pytest.mark.parametrize(
    "encoding, bom",
    [("utf-8", codecs.BOM_UTF8), ("utf-16-le", codecs.BOM_UTF16_LE), ("utf-16-be", codecs.BOM_UTF16_BE)],
)
def test_a_byte_order_mark_is_not_part_of_the_first_header_cell(tmp_path, encoding, bom):
    path = tmp_path / "bom.csv"
    path.write_bytes(bom + SET.encode(encoding))
    ins = InstructionSet.from_csv(path)
    assert ins.names == ("A", "B")
    np.testing.assert_array_equal(ins.values, [[0.5, 1.25], [0.75, -2.0]])


def test_a_spreadsheet_semicolon_export_is_understood_by_every_reader(tmp_path):
    plain = InstructionSet.from_csv(write(tmp_path, SET, "plain.csv"))
    semi = InstructionSet.from_csv(write(tmp_path, spreadsheet(SET), "semi.csv"))
    np.testing.assert_array_equal(semi.values, plain.values)
    np.testing.assert_array_equal(semi.t, plain.t)
    excel = InstructionSet.from_csv(write(tmp_path, "sep=;\n" + spreadsheet(SET), "excel.csv"))
    np.testing.assert_array_equal(excel.values, plain.values)
    tabbed = InstructionSet.from_csv(write(tmp_path, SET.replace(",", "\t"), "tab.csv"))
    np.testing.assert_array_equal(tabbed.values, plain.values)

    gravity = "t [s],gx [m/s^2],gy [m/s^2],gz [m/s^2]\n0,-9.81,0,0\n2.5,0,0.25,0\n"
    np.testing.assert_array_equal(read_gravity(write(tmp_path, spreadsheet(gravity), "g.csv")).g[1], [0, 0.25, 0])
    calib = "# param: mass [kg] = 0.18 +/- 0.01\nforce [N],colour\n1.5,blue\n2.25,red\n"
    table = read_calibration_table(write(tmp_path, spreadsheet(calib), "c.csv"), {"force": "N", "colour": None})
    np.testing.assert_array_equal(table.columns["force"], [1.5, 2.25])
    assert table.param("mass", "kg").value == 0.18  # '#' lines keep their decimal points
    video = "# frame: camera\nTime (s),x (cm),y (cm),z (cm)\n0,1.5,2,3\n0.5,1,2,3\n"
    obs = read_observation_table(write(tmp_path, spreadsheet(video), "v.csv"))
    np.testing.assert_allclose(obs.si(obs.need("x", "x"), "length"), [0.015, 0.01])


def test_a_file_mixing_decimal_commas_and_points_is_refused_saying_so(tmp_path):
    path = write(tmp_path, "t [s];A [rad]\n0;0,5\n1.5;0,75\n")
    with pytest.raises(InstructionSetError, match=r"line 3: decimal commas \('0,5', line 2\) and points"):
        InstructionSet.from_csv(path)


def test_a_quoted_decimal_comma_in_a_comma_file_is_explained(tmp_path):
    path = write(tmp_path, 't [s],A [rad]\n0,"0,5"\n')
    with pytest.raises(InstructionSetError, match=r"line 2, column 'A \[rad\]': '0,5' is not a number; write decimals"):
        InstructionSet.from_csv(path)


@pytest.mark.parametrize(
    "text, line, column, message",
    [
        ("t [s],A [rad]\n0,\n", 2, "A [rad]", "blank"),
        ("t [s],A [rad]\n0,x\n", 2, "A [rad]", "'x' is not a number"),
        ("t [s],A [rad]\n0,inf\n", 2, "A [rad]", "inf is not finite"),
        ("t [s],A [rad]\n0,1,2\n", 2, None, "3 values for 2 header columns"),
        ("t [s],A [rad],A [rad]\n0,1,2\n", 1, "A [rad]", "column 'A' appears twice"),
        ("# only a comment\n", None, None, "no header line"),
        ("0,1\n1,2\n", 1, None, "numbers, not a header"),
        ("t [s],A [rad]\n", 1, None, "too few data rows: 0, need at least 1"),
        (
            "t [ms],A [rad]\n0,1\n",
            1,
            "t [ms]",
            r"unit \[ms\] where \[s\] is expected; give it in \[s\] \(1 ms = 0.001 s\)",
        ),
        ("t [s],A\n0,1\n", 1, "A", r"no unit where \[rad\] is expected"),
    ],
)
def test_errors_name_the_file_line_and_column(tmp_path, text, line, column, message):
    path = write(tmp_path, text)
    with pytest.raises(InstructionSetError, match=message) as info:
        InstructionSet.from_csv(path)
    error = info.value
    assert isinstance(error, DataFileError) and str(error).startswith(str(path))
    assert (error.path, error.line, error.column) == (path, line, column)


def test_a_file_that_is_not_text_names_its_line(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes("# angle in \N{DEGREE SIGN}\nt [s],A [rad]\n0,1\n".encode("latin-1"))
    with pytest.raises(GravityError, match=r"line 1: not a text file \(UTF-8\)"):
        read_gravity(path)
    with pytest.raises(GravityError, match="cannot read the file"):
        read_gravity(tmp_path / "missing.csv")


def test_every_file_error_has_one_constructor_order():
    for cls, where in ((CalibrationDataError, "f.csv, line 3"), (ObservationError, "f.csv, row 3")):
        error = cls("bad", "f.csv", 3, "x [m]", fix="mend it")
        assert str(error).startswith(f"{where}, column 'x [m]': bad; ")
    with pytest.raises(TypeError, match="message, path, line"):
        CalibrationDataError("f.csv", 3, "bad")  # the old (path, line, message) order fails loudly
    assert str(InstructionSetError("a plain message")) == "a plain message"


def test_written_tables_read_back_and_are_written_atomically(tmp_path):
    path = tmp_path / "w.csv"
    write_csv(path, ["t [s]", "name", "x [m]"], [["0.5", "a, b", "1e-3"]], ["made by a test"], {"frame": "inertial"})
    assert not (tmp_path / "w.csv.tmp").exists()
    table = CsvTable.read(path)
    assert table.meta_value("frame") == "inertial" and table.texts(table.column("name"))[0] == "a, b"
    log = CsvWriter(tmp_path / "log.csv", ["k", "v [s]"], ["a log"])
    log.row([1, "0.25"])
    assert (tmp_path / "log.csv").read_text() == "# a log\nk,v [s]\n1,0.25\n"  # flushed row by row
    log.comment("end: done")
    log.close()
    log.close()
    assert CsvTable.read(tmp_path / "log.csv").meta_value("end") == "done"
