"""pytest of vis/protocol_map.py on made-up campaign folders (ctest: Vis.ProtocolMap): the table's means,
standard deviations and letter test, the shipped value read from the scene (a stage key falling back to the
scene-level key), and the letter's central finding over C points, D points and the pairs with the same final
compression."""
import json
import os
import subprocess
import sys

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "vis", "protocol_map.py")


def campaign(root, name, groups, scene_text):
    """A campaign folder: groups is [(group, letter, param or None, {value: [(phi, z*, x0) per seed]})]."""
    os.makedirs(root)
    scene = os.path.join(root, "scene.toml")
    with open(scene, "w") as f:
        f.write(scene_text)
    runs, gs = [], []
    for group, letter, param, points in groups:
        gs.append({"name": group, "letter": letter, "scene": scene,
                   "matrix": {"sample.seed": [1, 2, 3], **({param: list(points)} if param else {})}})
        for value, seeds in points.items():
            for seed, (phi, z, x0) in enumerate(seeds, 1):
                run = f"{group}_{value}_{seed}"
                os.makedirs(os.path.join(root, "runs", run))
                with open(os.path.join(root, "runs", run, "summary.json"), "w") as f:
                    json.dump({"phi": phi, "z_star": z, "rattler_fraction": x0, "wall_seconds": 360.0}, f)
                coords = {"sample.seed": str(seed), **({param: json.dumps(value)} if param else {})}
                runs.append({"name": run, "dir": f"runs/{run}", "group": group, "state": "done", "coords": coords})
    # a run that has not finished is left out of every mean
    runs.append({"name": "late", "dir": "runs/late", "group": groups[0][0], "state": "pending",
                 "coords": {"sample.seed": "9"}})
    with open(os.path.join(root, "campaign.json"), "w") as f:
        json.dump({"campaign": name, "groups": gs, "runs": runs}, f)
    return root


def run_map(*dirs):
    out = subprocess.run([sys.executable, SCRIPT, *dirs, "--figures", os.path.join(dirs[0], "figs")],
                         capture_output=True, text=True, check=True)
    return out.stdout


def row(text, start):
    return next(line for line in text.splitlines() if line.startswith(start))


def test_table_letter_test_and_shipped_value(tmp_path):
    # B's letter: 0.627 +- 0.0002, 5.79 +- 0.007, 1.7 +- 0.2 %; the 0.01 point lies on it, the 0.1 point does not
    b = campaign(str(tmp_path / "B"), "protocol_B", [
        ("B", "B", None, {None: [(0.6240, 5.77, 0.022), (0.6250, 5.78, 0.020), (0.6245, 5.775, 0.024)]}),
        ("B_speed", "B", "numerics.max_inertia_number", {
            0.01: [(0.6270, 5.79, 0.017)] * 3,
            0.1: [(0.6270, 5.79, 0.030)] * 3}),
    ], "[numerics]\nmax_inertia_number = 0.001\n")
    text = run_map(b)
    assert row(text, "| shipped |") == "| shipped | | 3 | 0.6245 ± 0.0005 | 5.775 ± 0.005 | 2.2 ± 0.2 % | no |"
    assert row(text, "| `numerics.max_inertia_number` (shipped 0.001) | 0.01 |").endswith("| 1.7 ± 0.0 % | yes |")
    assert row(text, "| `numerics.max_inertia_number` (shipped 0.001) | 0.1 |").endswith("| 3.0 ± 0.0 % | no |")
    assert "9 runs finished; their wall times add up to 0.90 h" in text
    with open(os.path.join(b, "map.md")) as f:
        assert "| the letter (B) | | 5 | 0.627 ± 0.0002 | 5.79 ± 0.007 | 1.7 ± 0.2 % | |" in f.read()


def test_central_finding_over_c_points_d_points_and_pairs(tmp_path):
    same = lambda phi, z: [(phi, z, 0.1)] * 3  # noqa: E731
    c = campaign(str(tmp_path / "C"), "protocol_C", [
        ("A", "A", None, {None: same(0.6360, 6.07)}),
        ("C", "C", None, {None: same(0.6340, 4.67)}),
        # 1.02: 0.0060 looser than A, fails; the weakly damped final compression (a stage key, shipped from the
        # scene's material.damping_ratio, 0.5) is 0.2 above the shipped D but within 0.15 of the D damped alike,
        # which is itself 0.18 above the shipped C
        ("C_dilation", "C", "stages.0.factor", {1.02: same(0.6300, 4.60)}),
        ("C_damping", "C", "stages.2.damping_ratio", {0.2: same(0.6345, 4.87)}),
    ], "[material]\ndamping_ratio = 0.5\n\n[[stages]]\ntype = \"dilate\"\nfactor = 1.005\n")
    d = campaign(str(tmp_path / "D"), "protocol_D", [
        ("D", "D", None, {None: same(0.5820, 4.67)}),
        ("D_damping", "D", "material.damping_ratio", {0.2: same(0.5850, 4.85), 0.5: same(0.5820, 4.70)}),
        # the same value of another key: no pair
        ("D_gas", "D", "sample.solid_fraction", {0.2: same(0.5800, 4.66)}),
    ], "[material]\ndamping_ratio = 0.98\n")
    text = run_map(c, d)
    assert "`stages.2.damping_ratio` (shipped 0.5) | 0.2 |" in text
    assert "Every C point against A (Φ 0.6360) and the shipped D (z* 4.670): holds at 1 of 3 points" in text
    assert row(text, "| stages.0.factor = 1.02 |") == "| stages.0.factor = 1.02 | -0.0060 | -0.070 | no |"
    assert row(text, "| stages.2.damping_ratio = 0.2 |") == "| stages.2.damping_ratio = 0.2 | -0.0015 | +0.200 | no |"
    assert "The shipped C (Φ 0.6340, z* 4.670) against every D point: holds at 2 of 3 points" in text
    assert row(text, "| material.damping_ratio = 0.2 |") == "| material.damping_ratio = 0.2 | -0.0020 | -0.180 | no |"
    # the shipped C's compression (damping 0.5) is D's at damping 0.5; D's gas point pairs with nothing
    assert "C and D with the same final compression (damping_ratio): holds at 2 of 2 points" in text
    assert row(text, "| C shipped / D material.damping_ratio = 0.5 |").endswith("| -0.0020 | -0.030 | yes |")
    assert row(text, "| C stages.2.damping_ratio = 0.2 / D material.damping_ratio = 0.2 |").endswith(
        "| -0.0015 | +0.020 | yes |")
