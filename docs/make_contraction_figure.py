"""The seed's 1 g / 0 g contraction question on the bundled arm: ``python docs/make_contraction_figure.py``.

Runs ``pantomime contraction-compare reach --speeds 0.25,0.5,1,2 --floors 2,0.5,0.1
--ensemble 16`` (the designer's min-tension plans of the bundled reach in 1 g and in 0 g,
on the bundled arm and on 16 arms drawn from the documented uncertainties, seed 0:
deterministic) and writes docs/contraction.png, docs/contraction.csv and
docs/contraction.md, which docs/guide.md quotes. About 2 minutes on 2 cores.
"""

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))  # this source tree's package and urdf/
from pantomime.cli import main  # noqa: E402

if __name__ == "__main__":
    out = DOCS / "_contraction"
    args = ["contraction-compare", "reach", "--speeds", "0.25,0.5,1,2", "--floors", "2,0.5,0.1", "--ensemble", "16",
            "--records", str(DOCS / "no-records"), "--out", str(out)]  # fmt: skip
    code = main(args)
    for suffix in ("png", "csv", "md"):
        (out / f"contraction_compare.{suffix}").replace(DOCS / f"contraction.{suffix}")
    (DOCS / "contraction.md").write_text(
        (DOCS / "contraction.md").read_text().replace("contraction_compare.png", "contraction.png")
    )
    out.rmdir()
    raise SystemExit(code)
