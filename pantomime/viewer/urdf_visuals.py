"""The URDF's visual geometry, checked before the viewer draws it (yourdfpy, independently of Pinocchio).

The physics reads only the URDF's joints and inertials; its ``<visual>`` elements matter
to the viewer alone, and Pinocchio loads them without complaint when a mesh file is
missing (it fails later, inside the viewer, naming no link) or a box has a zero side
(drawn as nothing). A second, independent reader (yourdfpy) checks them first: the
URDF's structure (yourdfpy's own validation: one shape per geometry, names, joint
types), every shape's dimensions (positive, finite) and every mesh file (present,
relative to the URDF or absolute). Errors name the file, the link and the fix.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..errors import ModelFileError


def check_visuals(urdf_path: str | Path) -> int:
    """Check the ``<visual>`` geometry of ``urdf_path``; returns how many visuals it has.

    Raises:
        ModelFileError: the file cannot be parsed, fails yourdfpy's validation, or a
            visual has a non-positive or non-finite dimension or a missing mesh file.
    """
    import yourdfpy

    path = Path(urdf_path)
    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as e:  # yourdfpy raises whatever its XML parser raised
        raise ModelFileError(f"{path}: not a readable URDF ({e}); check the XML") from e
    if not urdf.validate():
        raise ModelFileError(f"{path}: {urdf.errors[0]}; see the URDF specification (wiki.ros.org/urdf/XML)")
    count = 0
    for link in urdf.robot.links:
        for k, visual in enumerate(link.visuals):
            _check_geometry(path, f"link '{link.name}', <visual> #{k + 1}", visual.geometry)
            count += 1
    return count


def _check_geometry(path: Path, where: str, geometry) -> None:
    sizes: dict[str, Any] = {}
    if geometry.box is not None:
        sizes = {"box size": geometry.box.size}
    elif geometry.cylinder is not None:
        sizes = {"cylinder radius": geometry.cylinder.radius, "cylinder length": geometry.cylinder.length}
    elif geometry.sphere is not None:
        sizes = {"sphere radius": geometry.sphere.radius}
    elif geometry.mesh is not None:
        _check_mesh(path, where, geometry.mesh)
        sizes = {"mesh scale": geometry.mesh.scale} if geometry.mesh.scale is not None else {}
    for name, value in sizes.items():
        values = [float(v) for v in (value if hasattr(value, "__len__") else [value])]
        if not values or not all(math.isfinite(v) and v > 0 for v in values):
            raise ModelFileError(
                f"{path}: {where}: {name} {values} must be positive [m]; give every dimension in metres, > 0"
            )


def _check_mesh(path: Path, where: str, mesh) -> None:
    name = str(mesh.filename)
    if "://" in name and not name.startswith("file://"):
        raise ModelFileError(
            f"{path}: {where}: mesh {name!r} needs a resolver the viewer does not have; "
            "give the file's path relative to the URDF"
        )
    file = Path(name.removeprefix("file://"))
    file = file if file.is_absolute() else path.parent / file
    if not file.is_file():
        raise ModelFileError(f"{path}: {where}: mesh file {file} is missing; put it there or fix the filename")
