"""Generators of the built-in scene descriptions: the paper's Starmaze and a grid of rooms.

They wrote ``scenes/starmaze.json`` and ``scenes/four-rooms.json``; the tests check that the
shipped files still match them. Lengths in metres, headings in degrees.
"""

from __future__ import annotations

import math
from typing import Any


def starmaze_dict(arms: int = 9, arm_width: float = 0.6, arm_length: float = 1.2) -> dict[str, Any]:
    """The paper's Figure 5 Starmaze as a scene description (``scenes/starmaze.json``).

    A convex centre of one colour (region 0, red floor and wall tips) and ``arms`` identical
    corridors of another (region 1, blue), ``arm_width`` wide and ``arm_length`` long (metres).
    """
    half = arm_width / 2
    step = 2 * math.pi / arms
    r_join = half / math.sin(step / 2)
    joins = [
        (r_join * math.cos((k + 0.5) * step), r_join * math.sin((k + 0.5) * step))
        for k in range(arms)
    ]
    walls, regions, starts = [], [], []
    regions.append(
        {
            "id": 0,
            "name": "centre",
            "points": [[round(x, 6), round(y, 6)] for x, y in joins],
            "rgb": "red",
        }
    )
    reach = r_join * math.cos(step / 2) + arm_length
    for k in range(arms):
        a = k * step
        ux, uy, nx, ny = math.cos(a), math.sin(a), -math.sin(a), math.cos(a)
        base = r_join * math.cos(step / 2)
        p_left, p_right = joins[k], joins[k - 1]
        e_left = (reach * ux + half * nx, reach * uy + half * ny)
        e_right = (reach * ux - half * nx, reach * uy - half * ny)
        b_left = (base * ux + half * nx, base * uy + half * ny)
        b_right = (base * ux - half * nx, base * uy - half * ny)
        tip = 0.12
        t_left = (p_left[0] + tip * ux, p_left[1] + tip * uy)
        t_right = (p_right[0] + tip * ux, p_right[1] + tip * uy)
        walls += [
            {"from": list(p_left), "to": list(t_left), "rgb": "red"},
            {"from": list(t_left), "to": list(e_left), "rgb": "blue"},
            {"from": list(p_right), "to": list(t_right), "rgb": "red"},
            {"from": list(t_right), "to": list(e_right), "rgb": "blue"},
            {"from": list(e_left), "to": list(e_right), "rgb": "blue"},
        ]
        regions.append(
            {
                "id": 1,
                "name": f"arm-{k}",
                "points": [list(b_right), list(e_right), list(e_left), list(b_left)],
                "rgb": "blue",
            }
        )
        if k in (0, 3, 6):
            d = base + 0.6 * arm_length
            starts.append([d * ux, d * uy, math.degrees(a) + 180.0])
    starts.insert(0, [0.0, 0.0, 0.0])

    def rnd(obj: Any) -> Any:
        if isinstance(obj, float):
            return round(obj, 6)
        if isinstance(obj, list | tuple):
            return [rnd(v) for v in obj]
        if isinstance(obj, dict):
            return {k: rnd(v) for k, v in obj.items()}
        return obj

    ext = reach + 0.1
    return rnd(
        {
            "name": "starmaze",
            "description": f"The paper's Figure 5 Starmaze: a red centre and {arms} identical "
            f"blue arms {arm_width} m wide and {arm_length} m long.",
            "bounds": [-ext, -ext, ext, ext],
            "floor_rgb": "lightgrey",
            "wall_height": 0.6,
            "wall_thickness": 0.04,
            "light": {"diffuse": 0.55, "ambient": 0.4, "height": 2.5, "grid": [3, 3]},
            "walls": walls,
            "regions": regions,
            "starts": starts,
        }
    )


def rooms_dict(nx: int = 2, ny: int = 2, room: float = 1.6, door: float = 0.55) -> dict[str, Any]:
    """A grid of ``nx`` by ``ny`` identical furnished rooms (``scenes/four-rooms.json``).

    Each room is ``room`` metres square with the same wall colours and furniture, and rooms are
    joined by doorways ``door`` metres wide in the middle of every inner wall: repeated rooms make
    aliasing that only the sequence of rooms can resolve. Region ids number the rooms.
    """
    walls, boxes, cylinders, regions, starts = [], [], [], [], []
    x0, y0 = -nx * room / 2, -ny * room / 2
    side_colours = {"south": "orange", "east": "green", "north": "purple", "west": "cyan"}
    for i in range(nx):
        for j in range(ny):
            ax, ay = x0 + i * room, y0 + j * room
            bx, by = ax + room, ay + room
            mx, my = (ax + bx) / 2, (ay + by) / 2
            regions.append(
                {
                    "id": i * ny + j,
                    "name": f"room-{i}-{j}",
                    "points": [[ax, ay], [bx, ay], [bx, by], [ax, by]],
                }
            )
            q = 0.0125  # each room lines its own side of a shared wall: half the thickness
            sides = {
                "south": ((ax, ay + q), (bx, ay + q), j > 0),
                "east": ((bx - q, ay), (bx - q, by), i < nx - 1),
                "north": ((bx, by - q), (ax, by - q), j < ny - 1),
                "west": ((ax + q, by), (ax + q, ay), i > 0),
            }
            for side, ((px, py), (qx, qy), inner) in sides.items():
                colour = side_colours[side]
                if inner:
                    ux, uy = (qx - px) / room, (qy - py) / room
                    g0 = room / 2 - door / 2
                    g1 = room / 2 + door / 2
                    walls.append(
                        {
                            "from": [px, py],
                            "to": [px + ux * g0, py + uy * g0],
                            "rgb": colour,
                            "thickness": 2 * q,
                        }
                    )
                    walls.append(
                        {
                            "from": [px + ux * g1, py + uy * g1],
                            "to": [qx, qy],
                            "rgb": colour,
                            "thickness": 2 * q,
                        }
                    )
                else:
                    walls.append(
                        {"from": [px, py], "to": [qx, qy], "rgb": colour, "thickness": 2 * q}
                    )
            boxes.append(
                {"centre": [ax + 0.3, by - 0.22], "size": [0.45, 0.3, 0.45], "rgb": "brown"}
            )
            cylinders.append(
                {"centre": [bx - 0.3, ay + 0.3], "radius": 0.09, "height": 0.5, "rgb": "yellow"}
            )
            starts.append([mx, my, 90.0 * ((i + 2 * j) % 4)])
    return {
        "name": "four-rooms" if (nx, ny) == (2, 2) else f"rooms-{nx}x{ny}",
        "description": f"{nx * ny} identical furnished rooms, {room} m square, joined by "
        f"{door} m doorways.",
        "bounds": [x0 - 0.05, y0 - 0.05, -x0 + 0.05, -y0 + 0.05],
        "floor_rgb": "beige",
        "wall_height": 0.7,
        "wall_thickness": 0.05,
        "light": {"diffuse": 0.45, "ambient": 0.4, "height": 2.5, "grid": [2 * nx, 2 * ny]},
        "walls": walls,
        "boxes": boxes,
        "cylinders": cylinders,
        "regions": regions,
        "starts": starts,
    }
