"""Draw the bundled office floor plan, src/anchorplan/data/sites/office-floor.dxf, with ezdxf.

A 40 × 25 m floor in millimetres ($INSUNITS = 4): concrete outer walls (layer OUTLINE), a 3 m
corridor along x between two 0.2 m concrete walls (WALLS-CONCRETE), five rooms south of it and
four north, split by plasterboard partitions (WALLS-PARTITION), one 1 m door per room in the
corridor wall (DOORS). docs/sites.md gives the layer table and the figures a test checks.

    python examples/make_office_floor.py [OUT.dxf]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import ezdxf

LENGTH, DEPTH = 40.0, 25.0           # [m]
CORRIDOR = (11.0, 14.0)              # corridor walls' centre lines, y [m]
SOUTH_PARTITIONS = (8.0, 16.0, 24.0, 32.0)   # x [m]: five 8 m rooms
NORTH_PARTITIONS = (10.0, 20.0, 30.0)        # x [m]: four 10 m rooms
DOOR_WIDTH = 1.0                     # [m], 1 m in from each room's west partition
MM = 1000.0


def draw(path: Path) -> None:
    """Write the drawing to ``path`` (same bytes for the same ezdxf version)."""
    # fixed GUIDs and time stamps: the committed file only changes when the plan does
    ezdxf.options.write_fixed_meta_data_for_testing = True
    document = ezdxf.new("R2010")
    document.header["$INSUNITS"] = 4
    for name, colour in (("OUTLINE", 7), ("WALLS-CONCRETE", 1), ("WALLS-PARTITION", 3), ("DOORS", 5), ("TEXT", 8)):
        document.layers.add(name, color=colour)
    space = document.modelspace()

    def line(layer: str, a: tuple[float, float], b: tuple[float, float]) -> None:
        space.add_line((a[0] * MM, a[1] * MM), (b[0] * MM, b[1] * MM), dxfattribs={"layer": layer})

    outline = [(0.0, 0.0), (LENGTH, 0.0), (LENGTH, DEPTH), (0.0, DEPTH)]
    space.add_lwpolyline([(x * MM, y * MM) for x, y in outline], close=True, dxfattribs={"layer": "OUTLINE"})
    for y in CORRIDOR:
        line("WALLS-CONCRETE", (0.0, y), (LENGTH, y))
    for x in SOUTH_PARTITIONS:
        line("WALLS-PARTITION", (x, 0.0), (x, CORRIDOR[0]))
    for x in NORTH_PARTITIONS:
        line("WALLS-PARTITION", (x, CORRIDOR[1]), (x, DEPTH))
    for west in (0.0, *SOUTH_PARTITIONS):
        line("DOORS", (west + 1.0, CORRIDOR[0]), (west + 1.0 + DOOR_WIDTH, CORRIDOR[0]))
    for west in (0.0, *NORTH_PARTITIONS):
        line("DOORS", (west + 1.0, CORRIDOR[1]), (west + 1.0 + DOOR_WIDTH, CORRIDOR[1]))
    space.add_text("office floor, 40 x 25 m", dxfattribs={"layer": "TEXT", "height": 500}).set_placement((1000, 26000))
    document.saveas(path)


if __name__ == "__main__":
    if os.environ.get("PYTHONHASHSEED") != "0":
        # ezdxf writes some tables in set order: a fixed hash seed gives the same bytes each run
        os.execve(sys.executable, [sys.executable, *sys.argv], {**os.environ, "PYTHONHASHSEED": "0"})
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "src/anchorplan/data/sites/office-floor.dxf"
    draw(target)
    print(target)
