#!/usr/bin/env python3
"""Writes the sample scenes of scenes/ (placement files, docs/FORMAT.md) from the development
collections (scripts/fetch_data.sh): a street of buildings and cars, a living room and a table top
(paper figures 1 and 15), with named camera views. Each model is scaled to a real-world size (its models come in metres,
centimetres or arbitrary units) and stood on y = 0 at a chosen spot; the files name the meshes as
"data:<collection>/<file>", resolved against the data folder when the scene is read.

    scripts/make_scenes.py [--bin build/release/host/coabstract]

A development tool (needs python3 and the data); its output is committed.
"""
import argparse, json, math, os, pathlib, subprocess

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = pathlib.Path(os.environ.get("COAB_DATA_DIR") or
                    pathlib.Path(os.environ.get("XDG_CACHE_HOME") or
                                 pathlib.Path.home() / ".cache") / "coabstract" / "data")


def bbox(binary, name):
    out = subprocess.run([binary, "info", "--json", str(DATA / name)], check=True,
                         capture_output=True, text=True).stdout.splitlines()[0]
    r = json.loads(out)
    return r["bbox_min"], r["bbox_max"]


def place(binary, name, size, axis, at, yaw=0.0):
    """An instance of `name` whose extent along `axis` ('x', 'y', 'z' or 'xz' = the longer of the
    two horizontal ones) is `size` metres, centred at (at[0], at[1]) in x and z, on y = 0,
    turned by `yaw` degrees about +y."""
    lo, hi = bbox(binary, name)
    ext = [h - l for l, h in zip(lo, hi)]
    e = max(ext[0], ext[2]) if axis == "xz" else ext["xyz".index(axis)]
    s = size / e
    centre = [(l + h) / 2 for l, h in zip(lo, hi)]
    # world = s R (model) + t; R turns about y, so the centre's x and z turn with it.
    a = math.radians(yaw)
    cx = math.cos(a) * centre[0] + math.sin(a) * centre[2]
    cz = -math.sin(a) * centre[0] + math.cos(a) * centre[2]
    inst = {"translation": [round(at[0] - s * cx, 6), round(-s * lo[1], 6),
                            round(at[1] - s * cz, 6)],
            "scale": float("%.6g" % s)}
    if yaw:
        inst["rotation"] = {"axis": [0, 1, 0], "degrees": yaw}
    return name, inst


def view(name, eye, target, fov, up=None):
    """A named camera (metres, world frame): at `eye` looking at `target`, `fov` degrees across
    the image height; `up` only when it is not +y."""
    v = {"name": name, "eye": eye, "target": target}
    if up:
        v["up"] = up
    v["fov_y_degrees"] = fov
    return v


def write(path, placed, views):
    models = {}
    for name, inst in placed:
        models.setdefault(name, []).append(inst)
    doc = {"format": "coab-placement", "version": 1,
           "models": [{"file": "data:" + n, "instances": i} for n, i in models.items()],
           "views": views}
    path.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"{path.relative_to(ROOT)}: {len(models)} models, {len(placed)} instances, "
          f"{len(views)} views")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bin", default=str(ROOT / "build/release/host/coabstract"))
    b = p.parse_args().bin

    houses = ["fg_Detached-1.obj", "fg_MontHse1Grey_Green.obj", "fg_SDHouse1.obj",
              "fg_SDHouse2.obj", "fg_germansemidetached1.obj", "fg_germanvillagehouse1.obj",
              "fg_red-barn.obj", "fg_SDBungalow1.obj"]
    street = []
    for i, h in enumerate(houses):  # buildings in metres already: their own sizes
        lo, hi = bbox(b, "buildings/" + h)
        side = -1 if i % 2 == 0 else 1
        street.append(place(b, "buildings/" + h, max(hi[0] - lo[0], hi[2] - lo[2]), "xz",
                            (side * 13.0, -30.0 + 16.0 * (i // 2)), 90.0 * side))
    cars = ["scopia_peugeot-308.obj", "scopia_smart-car.obj", "scopia_suv.obj",
            "kl_VW-new-beetle.obj", "scopia_van.obj", "bsby_fordFocus.obj"]
    lengths = [4.3, 2.7, 4.6, 4.1, 5.0, 4.4]
    for i, (c, l) in enumerate(zip(cars, lengths)):
        lane = -2.0 if i % 2 == 0 else 2.0
        street.append(place(b, "cars/" + c, l, "xz", (lane, -26.0 + 9.0 * i),
                            0.0 if lane > 0 else 180.0))
    # The houses line x = +-13 and the cars x = +-2, for z from -36 to 24; the aerial view has
    # the street across the image (north, -z, to the right).
    write(ROOT / "scenes/street.json", street,
          [view("overview", [36.0, 34.0, 52.0], [0.0, 0.0, -4.0], 45.0),
           view("street_level", [0.0, 1.7, 34.0], [0.0, 2.5, -30.0], 60.0),
           view("aerial", [0.0, 62.0, -6.0], [0.0, 0.0, -6.0], 45.0, up=[-1.0, 0.0, 0.0])])

    room = [place(b, "mixed/scopia_armchair3.obj", 0.95, "y", (-1.6, 0.8), 120.0),
            place(b, "mixed/sh3d_piano.obj", 1.45, "x", (1.2, -2.0)),
            place(b, "mixed/scopia_tv.obj", 1.1, "x", (-0.8, -2.0)),
            place(b, "mixed/scopia_table_lamp.obj", 0.55, "y", (-2.2, -1.6)),
            place(b, "mixed/sh3d_fridge.obj", 0.85, "y", (2.4, -1.8), -90.0),
            place(b, "chairs/scopia_chair4.obj", 0.9, "y", (0.4, 0.9), 200.0),
            place(b, "chairs/bsby_chair3.obj", 0.9, "y", (1.4, 0.5), 160.0),
            place(b, "chairs/sh3d_chair.obj", 0.9, "y", (0.9, 1.6), 10.0)]
    # The furniture stands in x from -2.4 to 2.4 and z from -2 to 1.6, the tallest 1.45 high.
    write(ROOT / "scenes/living_room.json", room,
          [view("overview", [3.0, 2.8, 4.2], [0.0, 0.4, -0.2], 45.0),
           view("doorway", [0.0, 1.6, 5.5], [0.0, 0.5, -0.5], 55.0)])

    table = [place(b, "mixed/sh3d_laptop.obj", 0.34, "x", (0.0, -0.1)),
             place(b, "mixed/kl_coffee-mug.obj", 0.1, "y", (0.3, 0.15)),
             place(b, "mixed/scopia_basic_camera.obj", 0.12, "x", (-0.3, 0.2), 30.0),
             place(b, "mixed/scopia_wine_bottle.obj", 0.3, "y", (0.45, -0.25)),
             place(b, "bottles_vases/scopia_vase1.obj", 0.22, "y", (-0.45, -0.25)),
             place(b, "bottles_vases/kl_spray-bottle.obj", 0.25, "y", (-0.55, 0.1)),
             place(b, "bottles_vases/scopia_jar.obj", 0.14, "y", (0.6, 0.2)),
             place(b, "bottles_vases/bs0_yogurtBottle.obj", 0.18, "y", (0.15, 0.35))]
    # The objects stand in x from -0.6 to 0.6 and z from -0.25 to 0.35, at most 0.3 high.
    write(ROOT / "scenes/table_top.json", table,
          [view("overview", [0.7, 0.8, 1.3], [0.0, 0.06, 0.0], 40.0),
           view("eye_level", [0.0, 0.15, 1.6], [0.0, 0.1, 0.0], 35.0)])


if __name__ == "__main__":
    main()
