"""Write docs/viewer.png: ``pantomime view --html`` rendered by the browser tests' own Chromium call.

Run from the repository root: ``python -m tests.viewer.make_readme_screenshot``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from tests.viewer.conftest import screenshot, write_page

POSE = "--pose=-90,60,180,90"  # [deg] arm raised forward-sideways, elbow bent: muscles at several tensions


def main() -> None:
    out = Path("docs/viewer.png")
    with tempfile.TemporaryDirectory() as tmp:
        page = write_page(Path(tmp), "readme", POSE)
        screenshot(page, out, size=(900, 650))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
